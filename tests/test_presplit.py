"""Triangle pre-splitting (paper §5): the budget ⌊β·m⌋, the pieces' boxes, the split planes, and the BVH built on
the pieces by the builders that take them (lbvh, trbvh, sweep_sah)."""

import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import trbvh
from bvh_checks import assert_valid_bvh
from conftest import load_scene, random_mesh
from rays import EmbreeReference, assert_agrees_with_embree, box_rays, diffuse_rays

presplit_references = trbvh._core.presplit_references
BUILDERS_WITH_PRESPLIT = [b for b in ("lbvh", "trbvh", "sweep_sah") if b in trbvh.BUILDERS]


def scene_arrays(name):
    if name == "demo":
        mesh = trbvh.demo_scene(20_000)
    else:
        mesh = load_scene(name)
    return np.ascontiguousarray(mesh.vertices, dtype=np.float32), np.ascontiguousarray(mesh.faces, dtype=np.int32)


def split_pieces(vertices, faces, beta):
    boxes, prims = presplit_references(vertices, faces, beta)
    return boxes.astype(np.float64), prims


def triangle_boxes(vertices, faces):
    tri = vertices[faces].astype(np.float64)
    return tri.min(axis=1), tri.max(axis=1)


def box_overlaps_triangle(boxes, tri, tol):
    """Separating-axis test of Akenine-Möller (2001) for each box (R, 2, 3) against its triangle (R, 3, 3), each
    box grown by tol (R,): no axis among the box normals, the triangle normal and the 9 edge cross products
    separates them."""
    center = 0.5 * (boxes[:, 0] + boxes[:, 1])
    half = 0.5 * (boxes[:, 1] - boxes[:, 0]) + tol[:, None]
    v = tri - center[:, None, :]
    edges = [v[:, 1] - v[:, 0], v[:, 2] - v[:, 1], v[:, 0] - v[:, 2]]
    axes = [np.broadcast_to(np.eye(3)[k], v[:, 0].shape) for k in range(3)]
    axes.append(np.cross(edges[0], edges[1]))
    axes += [np.cross(np.eye(3)[k], e) for k in range(3) for e in edges]
    overlap = np.ones(len(boxes), dtype=bool)
    for a in axes:
        p = np.einsum("rkd,rd->rk", v, a)
        r = np.einsum("rd,rd->r", half, np.abs(a))
        overlap &= (p.min(axis=1) <= r) & (p.max(axis=1) >= -r)
    return overlap


@pytest.mark.parametrize("name", ["sponza", "sibenik", "demo"])
@pytest.mark.parametrize("beta", [0.1, 0.3, 0.5])
def test_extra_references_stay_within_the_budget_and_meet_it_within_one_percent(name, beta):
    v, f = scene_arrays(name)
    boxes, prims = split_pieces(v, f, beta)
    budget = int(np.floor(np.float32(beta) * len(f)))
    extra = len(prims) - len(f)
    assert extra <= budget
    assert extra >= 0.99 * budget


def test_budget_is_respected_when_few_triangles_can_use_it():
    v, f = random_mesh(500, seed=4, size=0.01)
    big = np.array([[-10, -10, 0], [10, -10, 0], [0, 10, 1]], dtype=np.float32)
    v = np.vstack([v, big])
    f = np.vstack([f, np.arange(len(v) - 3, len(v), dtype=np.int32)[None]])
    for beta in (0.01, 0.2, 1.0, 3.0):
        _, prims = split_pieces(v, f, beta)
        assert len(f) <= len(prims) <= len(f) + int(np.floor(np.float32(beta) * len(f)))


@pytest.mark.parametrize("name", ["sponza", "sibenik"])
def test_pieces_lie_inside_their_triangles_box_and_overlap_the_triangle(name):
    v, f = scene_arrays(name)
    boxes, prims = split_pieces(v, f, 0.5)
    lo, hi = triangle_boxes(v, f)
    assert np.all(boxes[:, 0] >= lo[prims]) and np.all(boxes[:, 1] <= hi[prims])
    assert np.all(boxes[:, 0] <= boxes[:, 1])
    tri = v[f[prims]].astype(np.float64)
    scale = np.abs(tri).max(axis=(1, 2)) + (hi - lo)[prims].max(axis=1)
    assert box_overlaps_triangle(boxes, tri, 1e-6 * scale).all()


def test_pieces_of_a_triangle_appear_together_in_triangle_order():
    v, f = scene_arrays("sponza")
    _, prims = split_pieces(v, f, 0.3)
    assert np.all(np.diff(prims) >= 0)
    assert np.array_equal(np.unique(prims), np.arange(len(f)))


@pytest.mark.parametrize("name", ["sponza", "sibenik"])
def test_pieces_of_each_split_triangle_cover_it(name):
    """Every sampled point of a split triangle (its corners, edge midpoints and 32 random points) lies in one of
    its pieces' boxes: the pieces clip the triangle, and together they hold all of it."""
    v, f = scene_arrays(name)
    boxes, prims = split_pieces(v, f, 0.5)
    pieces = np.bincount(prims, minlength=len(f))
    split = np.flatnonzero(pieces > 1)
    assert split.size > 100
    rng = np.random.default_rng(1)
    bary = np.vstack([np.eye(3), [[0.5, 0.5, 0], [0, 0.5, 0.5], [0.5, 0, 0.5]], rng.dirichlet(np.ones(3), 32)])
    tri = v[f[split]].astype(np.float64)
    points = np.einsum("kj,tjd->tkd", bary, tri)  # (T, K, 3)

    first = np.concatenate([[0], np.cumsum(pieces)])[split]
    owner = np.repeat(np.arange(split.size), pieces[split])
    ref = np.concatenate([np.arange(a, a + n) for a, n in zip(first, pieces[split])])
    p = points[owner]
    tol = 4 * np.spacing(np.abs(p).astype(np.float32)).astype(np.float64)
    inside = np.all((p >= boxes[ref, None, 0] - tol) & (p <= boxes[ref, None, 1] + tol), axis=2)  # (R, K)
    covered = np.logical_or.reduceat(inside, np.concatenate([[0], np.cumsum(pieces[split])[:-1]]), axis=0)
    assert covered.all(), f"{np.count_nonzero(~covered)} sampled points in no piece"


def test_first_split_of_a_triangle_across_the_scene_is_at_the_root_median_plane():
    """§5.2: a triangle crossing the LBVH's root plane (the spatial median of the doubled centroids' grid along
    x) is cut there first, so that the root's children do not overlap."""
    v, f = random_mesh(2000, seed=9, size=0.05)
    big = np.array([[-9.7, -3, -2], [9.2, -1, 1], [0.3, 4, 2]], dtype=np.float32)
    v = np.vstack([v, big])
    f = np.vstack([f, np.arange(len(v) - 3, len(v), dtype=np.int32)[None]])
    boxes, prims = presplit_references(v, f, 1.5 / len(f))  # a budget of one split
    pieces = boxes[prims == len(f) - 1]
    assert len(pieces) == 2

    tri = v[f]
    doubled_centroid = tri.min(axis=1) + tri.max(axis=1)
    lo, hi = doubled_centroid.min(axis=0), doubled_centroid.max(axis=0)
    scale = np.float32(2**20) / (hi[0] - lo[0])
    plane = np.float32(0.5) * (lo[0] + np.float32(2**19) / scale)
    assert pieces[0, 1, 0] == pytest.approx(plane, rel=1e-6) and pieces[1, 0, 0] == pytest.approx(plane, rel=1e-6)
    assert pieces[0, 0, 0] == big[:, 0].min() and pieces[1, 1, 0] == big[:, 0].max()


def test_pieces_are_bounds_of_the_clipped_triangle_not_of_the_clipped_box():
    """A right triangle cut at x = c: the piece beyond the cut spans only the triangle's y-range there. (A tiny
    second triangle gives the grid its extent; the budget of one split goes to the large one.)"""
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [-3, -3, 0], [-2.99, -3, 0], [-3, -2.99, 0]], dtype=np.float32)
    f = np.array([[0, 1, 2], [3, 4, 5]], dtype=np.int32)
    boxes, prims = presplit_references(v, f, 0.5)
    assert prims.tolist() == [0, 0, 1]
    below, above = boxes[:2]
    cut = below[1, 0]
    assert 0 < cut < 1 and above[0, 0] == cut
    assert above[1, 1] == pytest.approx(1 - cut, rel=1e-6)  # the hypotenuse at the cut, not the box's top
    assert below[1, 1] == 1


def test_pieces_too_thin_to_cut_leave_the_rest_of_the_budget_unused():
    """Two triangles a few float steps wide (at 1e6, where a step is 1/16): their pieces soon cannot be cut, so
    most of a budget of 20 splits stays unused; what was cut stays inside and covers each triangle."""
    u = np.float32(0.0625)
    base = np.array([[0, 0, 0], [4, 0, 0], [0, 4, 1]], dtype=np.float32) * u + np.float32(1e6)
    v = np.vstack([base, base + 8 * u])
    f = np.array([[0, 1, 2], [3, 4, 5]], dtype=np.int32)
    boxes, prims = presplit_references(v, f, 10.0)
    assert 2 < len(prims) < 22
    assert np.all(np.diff(prims) >= 0)
    lo, hi = triangle_boxes(v, f)
    assert np.all(boxes[:, 0] >= lo[prims]) and np.all(boxes[:, 1] <= hi[prims])
    for t in range(2):
        mine = boxes[prims == t]
        for corner in v[f[t]]:
            assert np.any(np.all((mine[:, 0] <= corner) & (corner <= mine[:, 1]), axis=1))


@pytest.mark.parametrize("builder", BUILDERS_WITH_PRESPLIT)
def test_zero_budget_gives_the_unsplit_bvh(builder):
    v, f = scene_arrays("sponza")
    plain = trbvh.build(v, f, builder=builder).to_numpy()
    for beta in (0.0, 0.5 / len(f)):  # no budget, and a budget that rounds down to no split
        arrays = trbvh.build(v, f, builder=builder, split_budget=beta).to_numpy()
        for key in plain:
            np.testing.assert_array_equal(arrays[key], plain[key], err_msg=f"{key} at beta={beta}")


def test_zero_budget_leaves_one_reference_per_triangle():
    v, f = scene_arrays("sibenik")
    boxes, prims = split_pieces(v, f, 0.0)
    lo, hi = triangle_boxes(v, f)
    assert np.array_equal(prims, np.arange(len(f)))
    assert np.array_equal(boxes[:, 0], lo) and np.array_equal(boxes[:, 1], hi)


def test_pieces_are_identical_at_one_and_two_threads():
    v, f = scene_arrays("sibenik")
    a = presplit_references(v, f, 0.3, threads=1)
    b = presplit_references(v, f, 0.3, threads=2)
    np.testing.assert_array_equal(a[0], b[0])
    np.testing.assert_array_equal(a[1], b[1])


@pytest.mark.parametrize("builder", BUILDERS_WITH_PRESPLIT)
def test_bvh_over_split_references_is_identical_at_one_and_two_threads(builder):
    v, f = scene_arrays("demo")
    a = trbvh.build(v, f, builder=builder, split_budget=0.3, threads=1).to_numpy()
    b = trbvh.build(v, f, builder=builder, split_budget=0.3, threads=2).to_numpy()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


@pytest.mark.parametrize("builder", BUILDERS_WITH_PRESPLIT)
@pytest.mark.parametrize("name", ["sponza", "demo"])
def test_bvh_over_split_references_is_valid(builder, name):
    v, f = scene_arrays(name)
    bvh = trbvh.build(v, f, builder=builder, split_budget=0.3)
    assert_valid_bvh(bvh.to_numpy(), v, f, allow_duplicates=True)


@pytest.mark.parametrize("n", [1, 2, 40])
def test_bvh_over_split_references_is_valid_on_tiny_meshes(n):
    v, f = random_mesh(n, seed=n)
    bvh = trbvh.build(v, f, builder="lbvh", split_budget=2.0)
    assert_valid_bvh(bvh.to_numpy(), v, f, allow_duplicates=True)


@pytest.mark.parametrize("builder", BUILDERS_WITH_PRESPLIT)
@pytest.mark.parametrize("beta", [0.0, 0.3, 2.0])
def test_each_leafs_triangle_ids_are_sorted_with_repeats_merged(builder, beta):
    """The collapse (§3.1) sorts a leaf's ids and merges the pieces of one triangle: within every leaf the ids
    strictly increase, for leaves of every size (most hold 1 to 3)."""
    v, f = scene_arrays("sponza")
    a = trbvh.build(v, f, builder=builder, split_budget=beta).to_numpy()
    leaf = a["children"][:, 0] < 0
    start, count = a["prim_start"][leaf], a["prim_count"][leaf]
    ids = a["prim_ids"]
    # Each id but a leaf's first against the one before it.
    later = np.ones(len(ids), dtype=bool)
    later[start] = False
    assert count.min() >= 1 and set(np.unique(count)[:3]) == {1, 2, 3}
    assert np.all(ids[1:][later[1:]] > ids[:-1][later[1:]])


def test_stats_count_references_before_and_after_the_collapse_merges_repeats():
    v, f = scene_arrays("sponza")
    _, prims = presplit_references(v, f, 0.3)
    stats = trbvh.build(v, f, builder="lbvh", split_budget=0.3).stats
    assert stats["split_references"] == len(prims)
    assert len(f) < stats["references"] <= stats["split_references"]
    assert trbvh.build(v, f, builder="lbvh").stats["split_references"] == len(f)


def test_splitting_lowers_the_sah_cost_of_sponza():
    v, f = scene_arrays("sponza")
    plain = trbvh.build(v, f, builder="lbvh").sah_cost()
    split = trbvh.build(v, f, builder="lbvh", split_budget=0.3).sah_cost()
    assert split < 0.95 * plain


@pytest.mark.parametrize("builder", BUILDERS_WITH_PRESPLIT)
def test_closest_hits_over_split_references_agree_with_embree(builder):
    mesh = load_scene("sibenik")
    embree = EmbreeReference(mesh.vertices, mesh.faces)
    bvh = trbvh.build(mesh.vertices, mesh.faces, builder=builder, split_budget=0.5)
    assert bvh.stats["split_references"] > 1.49 * mesh.num_triangles
    for kind, make in (("diffuse", diffuse_rays), ("box", box_rays)):
        origins, directions = make(mesh, 100_000, seed=11)
        assert_agrees_with_embree(bvh, embree, origins, directions, f"sibenik, {builder}, beta 0.5, {kind} rays")


@pytest.mark.parametrize("builder", BUILDERS_WITH_PRESPLIT)
def test_closest_hit_distances_over_split_references_equal_the_unsplit_trees(builder):
    """The pieces only change which boxes are tested: every ray finds the same nearest distance, to the bit."""
    mesh = trbvh.demo_scene(20_000)
    origins, directions = diffuse_rays(mesh, 50_000, seed=12)
    plain = trbvh.build(mesh.vertices, mesh.faces, builder=builder).intersect(origins, directions)
    split = trbvh.build(mesh.vertices, mesh.faces, builder=builder, split_budget=3.0).intersect(origins, directions)
    np.testing.assert_array_equal(split.t, plain.t)
    assert np.isfinite(plain.t).mean() > 0.2


@pytest.mark.parametrize("beta", [-0.1, float("nan"), float("inf"), -float("inf")])
def test_negative_or_non_finite_budget_raises_value_error(beta):
    v, f = random_mesh(10)
    with pytest.raises(ValueError, match="split_budget"):
        trbvh.build(v, f, builder="lbvh", split_budget=beta)
    with pytest.raises(ValueError, match="beta"):
        presplit_references(v, f, beta)


def test_split_budget_with_sbvh_which_splits_by_itself_raises_value_error():
    v, f = random_mesh(10)
    with pytest.raises(ValueError, match="split_budget"):
        trbvh.build(v, f, builder="sbvh", split_budget=0.3)
    trbvh.build(v, f, builder="sbvh", split_budget=0.0)


def test_budget_beyond_the_reference_limit_raises_value_error():
    v, f = random_mesh(10)
    with pytest.raises(ValueError, match="split_budget"):
        trbvh.build(v, f, builder="lbvh", split_budget=2.0e8)


@pytest.mark.skipif(shutil.which("nvcc") is None, reason="nvcc not found")
def test_split_math_compiles_as_device_code_for_sm90(tmp_path):
    source = Path(__file__).resolve().parent / "cuda" / "split_check.cu"
    cmd = ["nvcc", "-arch=sm_90", "-x", "cu", "-std=c++17", "-fmad=false",
           "-I", str(Path(__file__).resolve().parents[1] / "cpp" / "include"), "-c", str(source),
           "-o", str(tmp_path / "split_check.o")]
    result = subprocess.run(cmd, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert "warning" not in result.stderr.lower(), result.stderr


def test_the_priorities_cube_root_is_within_two_ulps_over_the_float_range():
    bits = np.arange(1, 0x7F800000, 997, dtype=np.uint32)  # every 997th positive finite float, subnormals included
    x = bits.view(np.float32)
    got = trbvh._core.cube_root(x).astype(np.float64)
    exact = np.cbrt(x.astype(np.float64))
    ulp = np.spacing(exact.astype(np.float32)).astype(np.float64)
    assert np.max(np.abs(got - exact) / ulp) <= 2.0
    assert np.array_equal(trbvh._core.cube_root(np.float32([0.0, -1.0, -0.0])), np.zeros(3, np.float32))


def test_a_first_split_without_the_clip_gives_the_clipped_splits_pieces():
    """split_whole_triangle_task (a task box that holds the whole triangle: its first split) takes the three
    vertices as they are; it must give split_task's pieces bit for bit, thin and degenerate triangles included."""
    rng = np.random.default_rng(7)
    n = 4000
    tri = rng.normal(size=(n, 3, 3)).astype(np.float32) * rng.choice([1e-3, 1.0, 1e3], size=(n, 1, 1)).astype(np.float32)
    tri[:400, 2] = tri[:400, 0] + (tri[:400, 1] - tri[:400, 0]) * np.float32(0.37)  # collinear corners
    tri[400:600, 1] = tri[400:600, 0]  # two corners alike
    tri[600:800, :, 1] = tri[600:800, :1, 1]  # flat in y
    tri[800:900] += np.float32(1e6)  # far from the origin: few floats between the corners
    boxes = np.stack([tri.min(axis=1), tri.max(axis=1)], axis=1)
    splits = rng.integers(1, 41, size=n).astype(np.int32)
    centroids2 = boxes[:, 0] + boxes[:, 1]
    lo, hi = centroids2.min(axis=0), centroids2.max(axis=0)
    holds, cut, pieces, piece_splits = trbvh._core.split_tasks(tri, boxes, splits, lo, hi, whole=False)
    holds_w, cut_w, pieces_w, piece_splits_w = trbvh._core.split_tasks(tri, boxes, splits, lo, hi, whole=True)
    assert holds.all() and holds_w.all()
    assert cut.sum() > 0.9 * n
    assert np.array_equal(cut, cut_w)
    assert np.array_equal(pieces[cut].view(np.uint32), pieces_w[cut].view(np.uint32))
    assert np.array_equal(piece_splits[cut], piece_splits_w[cut])
    assert np.array_equal(piece_splits[cut].sum(axis=1), splits[cut] - 1)


def test_a_box_that_cuts_its_triangle_does_not_hold_it_and_is_refused_without_the_clip():
    tri = np.float32([[[0, 0, 0], [1, 0, 0], [0, 1, 0]]])
    box = np.float32([[[0, 0, 0], [0.5, 1, 0]]])
    holds, cut, pieces, _ = trbvh._core.split_tasks(tri, box, np.int32([1]), [0, 0, 0], [1, 1, 0])
    assert not holds[0] and cut[0]
    assert pieces[0, :, 1, 0].max() <= 0.5  # clipped to the box, not the triangle's own extent
    with pytest.raises(ValueError, match="boxes: box 0 does not hold its whole triangle"):
        trbvh._core.split_tasks(tri, box, np.int32([1]), [0, 0, 0], [1, 1, 0], whole=True)
