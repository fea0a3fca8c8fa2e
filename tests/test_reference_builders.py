"""The paper's baselines: SweepSAH (MacDonald & Booth 1990) and SBVH (Stich et al. 2009), each followed by the
Eq. 2 leaf collapse. SweepSAH is checked against a brute-force SAH split at every node; SBVH's references against
the triangles they stand for; both against Embree on rays."""

import numpy as np
import pytest

import trbvh
from bvh_checks import assert_valid_bvh, sah_cost_float64
from conftest import load_scene, random_mesh
from rays import EmbreeReference, assert_agrees_with_embree, box_rays, diffuse_rays

# Ct so large next to Ci that the Eq. 2 collapse keeps every node: the intermediate tree shows through to_numpy().
NO_COLLAPSE = {"ci": 1.2, "ct": 1e6}


def triangle_boxes(vertices, faces):
    tri = vertices[faces]
    return tri.min(axis=1), tri.max(axis=1)


def half_area(lo, hi):
    d = hi.astype(np.float64) - lo.astype(np.float64)
    return d[..., 0] * d[..., 1] + d[..., 1] * d[..., 2] + d[..., 2] * d[..., 0]


def subtree_sizes(arrays):
    """References under each node; pre-order puts children after parents, so a reverse pass suffices."""
    children, count = arrays["children"], arrays["prim_count"]
    size = count.astype(np.int64).copy()
    for i in range(children.shape[0] - 1, -1, -1):
        if children[i, 0] >= 0:
            size[i] = size[children[i, 0]] + size[children[i, 1]]
    return size


def best_object_split_cost(lo, hi, ids):
    """Least A(L)·N(L) + A(R)·N(R) over every split plane: every axis and every cut of the order by (centroid,
    triangle id) between two distinct centroids. Infinite when all centroids are equal on every axis."""
    n = ids.size
    best = np.inf
    for axis in range(3):
        centroid2 = lo[:, axis] + hi[:, axis]  # float32, the builder's key
        order = np.lexsort((ids, centroid2))
        plo, phi = lo[order], hi[order]
        left = half_area(np.minimum.accumulate(plo), np.maximum.accumulate(phi))[:-1]
        right = half_area(np.minimum.accumulate(plo[::-1])[::-1], np.maximum.accumulate(phi[::-1])[::-1])[1:]
        k = np.arange(1, n)
        plane = centroid2[order][1:] != centroid2[order][:-1]
        if plane.any():
            best = min(best, float(np.min((left * k + right * (n - k))[plane])))
    return best


def separated_by_a_plane(lo, hi, left_ids, right_ids):
    """Whether on some axis every centroid of the left child lies below every centroid of the right child."""
    c = lo + hi
    return bool(np.any(c[left_ids].max(axis=0) < c[right_ids].min(axis=0)))


def split_cost(lo, hi, left_ids, right_ids):
    return (half_area(lo[left_ids].min(axis=0), hi[left_ids].max(axis=0)) * left_ids.size
            + half_area(lo[right_ids].min(axis=0), hi[right_ids].max(axis=0)) * right_ids.size)


@pytest.mark.parametrize("grid", [None, 0.25])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_sweep_sah_takes_the_least_sah_split_plane_at_every_node(seed, grid):
    """Against a brute force over all split planes. On a coarse grid (grid = 0.25) many centroids are equal, as in
    architectural scenes: no node parts equal centroids unless it has no plane at all, and then it is halved."""
    v, f = random_mesh(120, seed=seed, spread=3.0)
    if grid is not None:
        v = np.round(v / grid) * grid
    a = trbvh.build(v, f, builder="sweep_sah", **NO_COLLAPSE).to_numpy()
    assert np.all(a["prim_count"][a["children"][:, 0] < 0] == 1), "the collapse kept every node"
    lo, hi = triangle_boxes(v, f)
    size, start, prims = subtree_sizes(a), a["prim_start"], a["prim_ids"]
    for node in np.flatnonzero(a["children"][:, 0] >= 0):
        left, right = a["children"][node]
        left_ids = prims[start[left]:start[left] + size[left]]
        right_ids = prims[start[right]:start[right] + size[right]]
        ids = np.sort(np.concatenate([left_ids, right_ids]))
        best = best_object_split_cost(lo[ids], hi[ids], ids)
        if np.isinf(best):
            assert left_ids.size == ids.size // 2, f"node {node}: a pile of equal centroids is halved"
            continue
        assert separated_by_a_plane(lo, hi, left_ids, right_ids), f"node {node} parts equal centroids"
        assert split_cost(lo, hi, left_ids, right_ids) <= best * (1 + 1e-6), f"node {node} of {ids.size} references"


@pytest.mark.parametrize("builder", ["sweep_sah", "sbvh"])
@pytest.mark.parametrize("n", [0, 1, 2, 3, 17, 1000])
def test_tree_is_valid_on_random_meshes(builder, n):
    v, f = random_mesh(n, seed=n, size=3.0)
    assert_valid_bvh(trbvh.build(v, f, builder=builder).to_numpy(), v, f, allow_duplicates=builder == "sbvh")


@pytest.mark.parametrize("builder", ["sweep_sah", "sbvh"])
def test_identical_arrays_at_any_thread_count(builder):
    # Large enough that subtrees go to OpenMP tasks.
    v, f = random_mesh(15_000, seed=5)
    arrays = [trbvh.build(v, f, builder=builder, threads=t).to_numpy() for t in (1, 2, 3)]
    for other in arrays[1:]:
        for key in arrays[0]:
            np.testing.assert_array_equal(arrays[0][key], other[key], err_msg=key)


@pytest.mark.parametrize("builder", ["sweep_sah", "sbvh"])
def test_sah_cost_matches_float64_recomputation(builder):
    v, f = random_mesh(4000, seed=11, size=2.0)
    bvh = trbvh.build(v, f, builder=builder)
    assert bvh.sah_cost() == pytest.approx(sah_cost_float64(bvh.to_numpy()), rel=1e-5)


@pytest.mark.parametrize("builder", ["sweep_sah", "sbvh"])
def test_pile_of_identical_triangles_becomes_one_leaf(builder):
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=np.float32)
    f = np.tile(np.array([[0, 1, 2]], dtype=np.int32), (20_000, 1))
    bvh = trbvh.build(v, f, builder=builder)
    assert_valid_bvh(bvh.to_numpy(), v, f)
    assert bvh.stats["nodes"] == 1


def test_sweep_sah_halves_a_node_without_split_planes():
    """64 nested triangles whose boxes share one centroid have no plane between them: each node is halved (in id
    order), a tree of depth 6."""
    scale = np.arange(1, 65, dtype=np.float32)[:, None, None]
    v = (scale * np.array([[-1, -1, 0], [1, -1, 0], [0, 1, 0]], dtype=np.float32)).reshape(-1, 3)
    f = np.arange(v.shape[0], dtype=np.int32).reshape(-1, 3)
    a = trbvh.build(v, f, builder="sweep_sah", **NO_COLLAPSE).to_numpy()
    children = a["children"]
    depth = np.zeros(children.shape[0], dtype=np.int64)
    for i in range(children.shape[0]):  # pre-order: parents before children
        if children[i, 0] >= 0:
            depth[children[i]] = depth[i] + 1
    assert np.all(depth[children[:, 0] < 0] == 6)


def long_triangles(num, seed):
    """Thin triangles crossing the scene, so that object splits overlap and spatial splits pay."""
    rng = np.random.default_rng(seed)
    a = rng.uniform(-10, 10, size=(num, 3))
    b = rng.uniform(-10, 10, size=(num, 3))
    c = a + rng.normal(scale=0.3, size=(num, 3))
    v = np.stack([a, b, c], axis=1).reshape(-1, 3).astype(np.float32)
    return v, np.arange(3 * num, dtype=np.int32).reshape(-1, 3)


def assert_references_cover_triangles(arrays, vertices, faces, samples: int = 64):
    """Every point of a triangle lies in the box of some leaf that holds it: the clipped parts cover it. Checked on
    the corners and `samples` random points of each triangle split into several references."""
    leaves = np.flatnonzero(arrays["children"][:, 0] < 0)
    count = arrays["prim_count"][leaves]
    owner = np.repeat(leaves, count)
    prims = np.concatenate([arrays["prim_ids"][s:s + c] for s, c in zip(arrays["prim_start"][leaves], count)])
    order = np.argsort(prims, kind="stable")
    prims, boxes = prims[order], arrays["bounds"][owner[order]].astype(np.float64)
    first = np.searchsorted(prims, np.arange(faces.shape[0] + 1))
    tri = vertices[faces].astype(np.float64)
    whole = first[1:] - first[:-1] == 1
    lo, hi = tri.min(axis=1), tri.max(axis=1)
    one = boxes[first[:-1][whole]]
    assert np.all(one[:, 0] <= lo[whole]) and np.all(one[:, 1] >= hi[whole]), "an unsplit triangle pokes out"
    weights = np.concatenate([np.random.default_rng(0).dirichlet(np.ones(3), size=samples), np.eye(3)])
    for t in np.flatnonzero(~whole):
        points = weights @ tri[t]
        b = boxes[first[t]:first[t + 1]]
        slack = 1e-6 * (1 + np.abs(points))[:, None]
        inside = np.all((b[None, :, 0] <= points[:, None] + slack) & (b[None, :, 1] >= points[:, None] - slack), axis=2)
        assert inside.any(axis=1).all(), f"triangle {t} is not covered by its {b.shape[0]} references"


def test_sbvh_references_cover_their_triangles():
    v, f = long_triangles(300, seed=3)
    bvh = trbvh.build(v, f, builder="sbvh", sbvh_alpha=0.0)
    assert bvh.stats["split_references"] > f.shape[0], "spatial splits happened"
    assert_valid_bvh(bvh.to_numpy(), v, f, allow_duplicates=True)
    assert_references_cover_triangles(bvh.to_numpy(), v, f)


def test_sbvh_references_cover_sponzas_nearly_flat_triangles():
    """Sponza's floors are a few ulps thick: clipping them across their thin axis must still keep every part."""
    mesh = load_scene("sponza")
    bvh = trbvh.build(mesh.vertices, mesh.faces, builder="sbvh", **NO_COLLAPSE)
    assert_references_cover_triangles(bvh.to_numpy(), mesh.vertices, mesh.faces, samples=32)


def test_sbvh_references_stay_within_twice_the_triangles():
    """Long triangles over a field of small ones would be duplicated at almost every node; the allowance stops
    SBVH at the default limit of 2 references per triangle (the collapse is off, so leaves show every one)."""
    vb, fb = long_triangles(1000, seed=2)
    vs, fs = random_mesh(2000, seed=3, size=0.2)
    v, f = np.concatenate([vb, vs]), np.concatenate([fb, fs + vb.shape[0]])
    bvh = trbvh.build(v, f, builder="sbvh", sbvh_alpha=0.0, **NO_COLLAPSE)
    assert_valid_bvh(bvh.to_numpy(), v, f, allow_duplicates=True)
    assert 1.5 * f.shape[0] < bvh.stats["references"] <= 2 * f.shape[0]


def test_sbvh_without_spatial_splits_is_sweep_sah():
    """With α = 1 no overlap qualifies, and SBVH's object split is SweepSAH's sweep."""
    v, f = random_mesh(5000, seed=9, size=2.0)
    a = trbvh.build(v, f, builder="sbvh", sbvh_alpha=1.0).to_numpy()
    b = trbvh.build(v, f, builder="sweep_sah").to_numpy()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


def test_sbvh_sah_below_sweep_sah_on_sponza():
    mesh = load_scene("sponza")
    sbvh = trbvh.build(mesh.vertices, mesh.faces, builder="sbvh")
    sweep = trbvh.build(mesh.vertices, mesh.faces, builder="sweep_sah")
    assert_valid_bvh(sbvh.to_numpy(), mesh.vertices, mesh.faces, allow_duplicates=True)
    assert sbvh.sah_cost() < 0.9 * sweep.sah_cost()


def test_sweep_sah_tree_is_valid_on_each_shared_scene(scene):
    name, mesh = scene
    assert_valid_bvh(trbvh.build(mesh.vertices, mesh.faces, builder="sweep_sah").to_numpy(), mesh.vertices,
                     mesh.faces)


def test_dragon_sweep_sah_reproduces_the_paper():
    """Table 3 gives SweepSAH an SAH of 56.74 on DRAGON."""
    mesh = load_scene("dragon")
    assert trbvh.build(mesh.vertices, mesh.faces, builder="sweep_sah").sah_cost() == pytest.approx(56.74, rel=0.01)


def test_sbvh_rejects_a_bad_alpha():
    v, f = random_mesh(10)
    with pytest.raises(ValueError, match="sbvh_alpha"):
        trbvh.build(v, f, builder="sbvh", sbvh_alpha=2.0)


@pytest.mark.parametrize("builder", ["sweep_sah", "sbvh"])
def test_rays_agree_with_embree_on_sponza(builder):
    mesh = load_scene("sponza")
    bvh = trbvh.build(mesh.vertices, mesh.faces, builder=builder)
    embree = EmbreeReference(mesh.vertices, mesh.faces)
    for kind, rays in (("diffuse", diffuse_rays(mesh, 50_000, seed=7)), ("box", box_rays(mesh, 50_000, seed=8))):
        assert_agrees_with_embree(bvh, embree, *rays, f"sponza, {builder}, {kind} rays")


def test_heavily_split_sbvh_hits_what_the_unsplit_tree_hits():
    """Long triangles split at nearly every node: the hits are those of the unsplit triangles, ray for ray. (Embree
    itself disagrees with our watertight test on a few rays of this self-intersecting soup, whatever the builder.)"""
    v, f = long_triangles(2000, seed=6)
    mesh = trbvh.Mesh(v, f)
    split = trbvh.build(v, f, builder="sbvh", sbvh_alpha=0.0)
    assert split.stats["split_references"] > 1.1 * f.shape[0]
    unsplit = trbvh.build(v, f, builder="sweep_sah")
    for rays in (diffuse_rays(mesh, 50_000, seed=9), box_rays(mesh, 50_000, seed=10)):
        a, b = split.intersect(*rays), unsplit.intersect(*rays)
        np.testing.assert_array_equal(a.t, b.t)
        np.testing.assert_array_equal(a.prim, b.prim)
