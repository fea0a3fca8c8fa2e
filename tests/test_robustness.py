"""Robustness, after Embree's verify suite: garbage geometry (random bit patterns read as float32, random indices),
rays that must miss, many copies of one triangle, equal centroids, a scene far from the origin, scenes scaled by
powers of two and past float32's range, more than 2^24 triangles, odd input layouts, and a Bvh that outlives the
caller's arrays; for every builder where it applies."""

from __future__ import annotations

import gc
import weakref

import numpy as np
import pytest

import trbvh
from bvh_checks import assert_valid_bvh
from garbage_meshes import garbage
from conftest import random_mesh
from rays import MAX_DISAGREEMENT, EmbreeReference, box_rays, brute_force_closest, disagreements

#: (id, build() keywords): each builder, and the two that pre-split with a budget (paper §5).
CONFIGS = {
    "lbvh": dict(builder="lbvh"),
    "trbvh": dict(builder="trbvh"),
    "trbvh_split": dict(builder="trbvh", split_budget=0.3),
    "lbvh_split": dict(builder="lbvh", split_budget=0.3),
    "sweep_sah": dict(builder="sweep_sah"),
    "sbvh": dict(builder="sbvh"),
}
every_config = pytest.mark.parametrize("config", list(CONFIGS))


def builds(vertices, faces, config: str, **extra) -> trbvh.Bvh:
    return trbvh.build(vertices, faces, **CONFIGS[config], **extra)


def splits(config: str) -> bool:
    """Whether the configuration may reference a triangle more than once."""
    return config in ("sbvh", "trbvh_split", "lbvh_split")


def valid_rows(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """bool per triangle: every index in range and every corner finite (what invalid='skip' keeps)."""
    in_range = np.all((faces >= 0) & (faces < len(vertices)), axis=1)
    ok = in_range.copy()
    corners = vertices[faces[in_range]]
    ok[in_range] = np.isfinite(corners).reshape(-1, 9).all(axis=1)
    return ok


def assert_valid_over_kept(bvh: trbvh.Bvh, vertices, faces, kept: np.ndarray, config: str) -> None:
    """The BVH is valid over the triangles `kept`, its prim ids the input's indices of exactly those."""
    arrays = bvh.to_numpy()
    ids = np.flatnonzero(kept)
    assert np.array_equal(np.unique(arrays["prim_ids"]), ids), "prim ids are not the kept triangles' indices"
    local = np.full(len(faces), -1, dtype=np.int32)
    local[ids] = np.arange(len(ids), dtype=np.int32)
    assert_valid_bvh({**arrays, "prim_ids": local[arrays["prim_ids"]]}, vertices, faces[kept],
                     allow_duplicates=splits(config))


def assert_embree_agrees(bvh: trbvh.Bvh, vertices, faces, origins, directions, what: str) -> None:
    """Closest distances against Embree's over the same triangles: equal up to float32 rounding of the scene's
    coordinates (1e-4 relative, or 1e-6 of the largest coordinate, as both round the same corners differently),
    one side missing where the other hits on at most MAX_DISAGREEMENT of the rays (a ray through an edge);
    occluded says whether intersect hits."""
    hits = bvh.intersect(origins, directions)
    t_ref, _ = EmbreeReference(vertices, faces).closest(origins, directions)
    assert np.isfinite(t_ref).mean() > 0.05, f"{what}: too few rays hit to say anything"
    hit, hit_ref = hits.hit, np.isfinite(t_ref)
    both = hit & hit_ref
    scale = float(np.abs(vertices[faces]).max())
    far = np.abs(hits.t[both] - t_ref[both]) > 1e-4 * t_ref[both] + 1e-6 * scale
    assert not far.any(), f"{what}: {int(far.sum())} of {int(both.sum())} hit distances differ from Embree's: " \
                          f"ours {hits.t[both][far][:5]}, Embree {t_ref[both][far][:5]}"
    flips = int((hit != hit_ref).sum())
    assert flips <= MAX_DISAGREEMENT * len(hit), f"{what}: {flips} of {len(hit)} rays hit on one side only"
    assert np.array_equal(bvh.occluded(origins, directions), hit)


# --- garbage geometry -------------------------------------------------------------------------------------------

def test_garbage_vertices_raise_value_error_naming_the_first_bad_row():
    vertices, _ = garbage(3000, 3000, seed=1)
    faces = np.random.default_rng(2).integers(0, 3000, size=(3000, 3)).astype(np.int32)
    first = int(np.flatnonzero(~np.isfinite(vertices).all(axis=1))[0])
    for config in CONFIGS:
        with pytest.raises(ValueError, match=f"^vertices: row {first} is not finite"):
            builds(vertices, faces, config)


def test_garbage_indices_raise_value_error_naming_the_first_bad_row():
    vertices, faces = random_mesh(1000, seed=3)
    faces = np.random.default_rng(4).integers(-100, len(vertices) + 100, size=(1000, 3)).astype(np.int32)
    first = int(np.flatnonzero(~np.all((faces >= 0) & (faces < len(vertices)), axis=1))[0])
    for config in CONFIGS:
        with pytest.raises(ValueError, match=f"^faces: row {first} has "):
            builds(vertices, faces, config)


@every_config
def test_garbage_skipped_gives_a_valid_bvh_over_the_valid_triangles(config):
    vertices, faces = garbage(4000, 4000, seed=5)
    kept = valid_rows(vertices, faces)
    assert 0.3 < kept.mean() < 0.9  # both kinds of row are there in numbers
    bvh = builds(vertices, faces, config, invalid="skip")
    assert bvh.stats["skipped"] == int((~kept).sum())
    assert bvh.stats["triangles"] == int(kept.sum())
    assert_valid_over_kept(bvh, vertices, faces, kept, config)
    assert np.isfinite(bvh.to_numpy()["bounds"]).all()


@every_config
def test_skipped_garbage_among_a_mesh_leaves_the_hits_of_its_valid_triangles(config):
    """A random mesh with garbage rows interleaved (bit-pattern corners of the mesh's magnitudes or NaN/infinite,
    indices out of range, rows that mix good and garbage corners): rays inside the mesh see what Embree sees over
    the valid triangles, the finite garbage included, and never a skipped triangle."""
    good_v, good_f = random_mesh(3000, seed=6)
    bad_v, bad_f = garbage(1500, 1500, seed=7, exponents=(124, 131))
    vertices = np.concatenate([good_v, bad_v])
    rng = np.random.default_rng(8)
    bad_f = np.where(bad_f >= 0, bad_f + len(good_v), bad_f)  # into the garbage vertices, or out of range
    bad_f[::3, 0] = rng.integers(0, len(good_v), size=len(bad_f[::3]))
    faces = np.concatenate([good_f, bad_f])[rng.permutation(len(good_f) + len(bad_f))]
    kept = valid_rows(vertices, faces)
    bvh = builds(vertices, faces, config, invalid="skip")
    assert bvh.stats["skipped"] == int((~kept).sum()) > 0
    assert_valid_over_kept(bvh, vertices, faces, kept, config)
    origins, directions = box_rays(trbvh.Mesh(good_v, good_f), 20_000, seed=9)
    assert_embree_agrees(bvh, vertices, faces[kept], origins, directions, f"{config}, skipped garbage")
    hits = bvh.intersect(origins, directions)
    assert np.all(kept[hits.prim[hits.hit]]), "a ray hit a skipped triangle"


@every_config
def test_skipped_garbage_of_every_magnitude_leaves_a_bvh_that_traces(config):
    """Bit patterns of all exponents, finite ones up to ±3e38 kept: slivers far beyond what float32 resolves at the
    mesh's scale (Embree's test overflows on them, and hits are not decidable in float32), so the rays are only
    held to hit kept triangles at finite distances, and the mesh alone to agree with Embree where no garbage is
    in the way."""
    good_v, good_f = random_mesh(2000, seed=24)
    bad_v, bad_f = garbage(1000, 1000, seed=25)
    vertices = np.concatenate([good_v, bad_v])
    bad_f = np.where(bad_f >= 0, bad_f + len(good_v), bad_f)
    bad_f[::2, 0] = np.random.default_rng(26).integers(0, len(good_v), size=len(bad_f[::2]))
    faces = np.concatenate([good_f, bad_f])
    kept = valid_rows(vertices, faces)
    bvh = builds(vertices, faces, config, invalid="skip")
    assert bvh.stats["skipped"] == int((~kept).sum()) > 0
    assert_valid_over_kept(bvh, vertices, faces, kept, config)
    origins, directions = box_rays(trbvh.Mesh(good_v, good_f), 5_000, seed=27)
    hits = bvh.intersect(origins, directions)
    assert hits.hit.mean() > 0.3 and np.all(kept[hits.prim[hits.hit]]), "a ray hit a skipped triangle"
    assert np.all(np.isfinite(hits.t[hits.hit])) and np.all(hits.t[hits.hit] >= 0)
    assert np.array_equal(bvh.occluded(origins, directions), hits.hit)
    mesh_only = EmbreeReference(good_v, good_f).closest(origins, directions)[0]
    assert np.all(hits.t <= mesh_only * (1 + 1e-4) + 1e-5), "a hit of the mesh alone was lost"


@every_config
def test_a_mesh_of_only_invalid_triangles_skipped_gives_an_empty_bvh(config):
    vertices = np.float32([[0, 0, 0], [1, 0, 0], [np.nan, 1, 0]])
    bvh = builds(vertices, np.int32([[0, 1, 2], [0, 1, 3], [-1, 0, 1]]), config, invalid="skip")
    assert bvh.stats["skipped"] == 3 and bvh.stats["triangles"] == 0 and bvh.stats["nodes"] == 0
    assert not bvh.intersect(np.float32([[0.2, 0.2, 1]]), np.float32([[0, 0, -1]])).hit.any()


# --- rays that must miss ----------------------------------------------------------------------------------------

@every_config
def test_nan_inf_and_zero_direction_rays_miss_beside_normal_ones(config):
    vertices, faces = random_mesh(2000, seed=10)
    bvh = builds(vertices, faces, config)
    origins, directions = box_rays(trbvh.Mesh(vertices, faces), 6000, seed=11)
    expected = bvh.intersect(origins, directions)
    assert expected.hit.mean() > 0.3
    o, d = origins.copy(), directions.copy()
    n = len(o) // 2
    rows = np.arange(0, n, 1)  # the first half goes bad, one way per row; the second half stays as it was
    kind = rows % 8
    for k, value in enumerate((np.nan, np.inf, -np.inf)):
        o[rows[kind == k], k] = value
        d[rows[kind == 3 + k], k] = value
    d[rows[kind == 6]] = 0.0
    d[rows[kind == 7]] = np.float32([np.nan, np.inf, 0.0])
    hits = bvh.intersect(o, d, count_steps=True)
    assert np.all(hits.prim[:n] == -1) and np.all(np.isinf(hits.t[:n]))
    assert np.all(hits.u[:n] == 0) and np.all(hits.v[:n] == 0) and np.all(hits.steps[:n] == 0)
    assert not bvh.occluded(o, d)[:n].any()
    assert np.array_equal(hits.t[n:], expected.t[n:]) and np.array_equal(hits.prim[n:], expected.prim[n:])


# --- degenerate distributions -----------------------------------------------------------------------------------

@every_config
def test_100000_copies_of_one_triangle(config):
    vertices = np.float32([[0, 0, 0], [1, 0, 0], [0, 1, 0]])
    faces = np.zeros((100_000, 3), dtype=np.int32) + np.int32([0, 1, 2])
    bvh = builds(vertices, faces, config)
    assert_valid_bvh(bvh.to_numpy(), vertices, faces, allow_duplicates=splits(config))
    hits = bvh.intersect(np.float32([[0.2, 0.3, 2], [0.6, 0.6, 2], [0.1, 0.1, -1]]),
                         np.float32([[0, 0, -1], [0, 0, -1], [0, 0, 1]]))
    assert hits.t.tolist() == [2.0, np.inf, 1.0]
    assert 0 <= hits.prim[0] < 100_000 and hits.prim[1] == -1 and 0 <= hits.prim[2] < 100_000
    assert hits.u[0] == pytest.approx(0.2) and hits.v[0] == pytest.approx(0.3)


@every_config
def test_all_centroids_equal(config):
    """20,000 triangles of every size and orientation around one common centroid: one Morton code, one sweep
    position. Rays agree with Embree."""
    rng = np.random.default_rng(12)
    corners = rng.normal(size=(20_000, 3, 3)) * rng.uniform(1e-3, 1.0, size=(20_000, 1, 1))
    corners -= corners.mean(axis=1, keepdims=True)
    vertices = (corners + 5.0).reshape(-1, 3).astype(np.float32)
    faces = np.arange(len(vertices), dtype=np.int32).reshape(-1, 3)
    bvh = builds(vertices, faces, config)
    assert_valid_bvh(bvh.to_numpy(), vertices, faces, allow_duplicates=splits(config))
    origins, directions = box_rays(trbvh.Mesh(vertices, faces), 10_000, seed=13)
    assert_embree_agrees(bvh, vertices, faces, origins, directions, f"{config}, equal centroids")


@every_config
def test_a_scene_a_million_units_from_the_origin(config):
    """Float32 resolves 1/16 there: the BVH stays valid and rays agree with Embree and with a float64 brute force
    over the same (rounded) corners."""
    vertices, faces = random_mesh(3000, seed=14)
    vertices = (vertices.astype(np.float64) + np.float64([1e6, -1e6, 1e6])).astype(np.float32)
    bvh = builds(vertices, faces, config)
    assert_valid_bvh(bvh.to_numpy(), vertices, faces, allow_duplicates=splits(config))
    origins, directions = box_rays(trbvh.Mesh(vertices, faces), 10_000, seed=15)
    assert_embree_agrees(bvh, vertices, faces, origins, directions, f"{config}, 1e6 from the origin")
    t_ref, _ = brute_force_closest(vertices, faces, origins[:1000], directions[:1000])
    assert disagreements(bvh.intersect(origins[:1000], directions[:1000]).t, t_ref, rel=1e-3).sum() <= 1


@every_config
@pytest.mark.parametrize("exponent", [-60, -20, 20, 50])
def test_scaling_by_a_power_of_two_gives_the_same_tree(config, exponent):
    """Scaling a scene by 2^k is exact in float32, and every decision (Morton codes over the scene's box, SAH
    comparisons, the treelet DP) is a ratio of lengths or areas: the tree is the same, its bounds scaled exactly,
    from about 1e-18 to 1e15 (beyond, areas times triangle counts leave float32's range; below, areas underflow)."""
    vertices, faces = random_mesh(2000, seed=28)
    expected = builds(vertices, faces, config).to_numpy()
    got = builds(vertices * np.float32(2.0**exponent), faces, config).to_numpy()
    for key in ("children", "prim_start", "prim_count", "prim_ids"):
        assert np.array_equal(got[key], expected[key]), key
    assert np.array_equal(got["bounds"], expected["bounds"] * np.float32(2.0**exponent))


@every_config
@pytest.mark.parametrize("exponent", [-50, 50, 70, 120])
def test_a_scene_beyond_float32s_cost_range_keeps_a_tree_and_is_traced_right(config, exponent):
    """At 2^50 (~1e15) a hit's plane distance n·p ~ |p|^3 leaves float32's range (at 2^-50 it is among its
    denormals), at 2^62 the SAH costs Ct·A·N do, at 2^70 the areas and edge functions: the build keeps a tree
    (costs saturate instead of tying at +inf and collapsing into one leaf) and the triangle test falls back to
    double precision, so the hits equal a float64 brute force's."""
    vertices, faces = random_mesh(1000, seed=31)
    vertices = vertices * np.float32(2.0**exponent)
    bvh = builds(vertices, faces, config)
    assert_valid_bvh(bvh.to_numpy(), vertices, faces, allow_duplicates=splits(config))
    assert bvh.stats["leaves"] > 100 and bvh.stats["depth"] < 40
    origins, directions = box_rays(trbvh.Mesh(vertices, faces), 2000, seed=32)
    hits = bvh.intersect(origins, directions)
    t_ref, _ = brute_force_closest(vertices, faces, origins, directions)
    assert np.isfinite(t_ref).mean() > 0.3
    assert disagreements(hits.t, t_ref, rel=1e-3).sum() <= 1
    assert np.array_equal(bvh.occluded(origins, directions), hits.hit)


# --- more than 2^24 triangles ----------------------------------------------------------------------------------

#: Cells per side of the grid of unit squares (two triangles each): 16,820,000 triangles, 50,460,000 vertices,
#: both past 2^24 = 16,777,216, where a count or an index in float32 or a 3·index in int32 would first go wrong.
GRID = 2900


def _memory_available() -> float:
    """GiB of memory available (Linux), inf where it cannot be read."""
    try:
        with open("/proc/meminfo") as meminfo:
            fields = dict(line.split(":", 1) for line in meminfo)
        return int(fields["MemAvailable"].split()[0]) / 2**20
    except (OSError, KeyError, ValueError):
        return float("inf")


@pytest.fixture(scope="module")
def grid_bvh():
    """The LBVH of GRID × GRID unit squares in the plane z = 0, each its own two triangles (a soup: no shared
    vertices); triangle 2c is the lower-left half of cell c = i·GRID + j at x = i, y = j. About 5 GiB at peak,
    10 s of build on 2 cores."""
    if _memory_available() < 8.0:
        pytest.skip(f"needs about 8 GiB of free memory, {_memory_available():.1f} GiB available")
    i, j = (a.ravel() for a in np.meshgrid(np.arange(GRID, dtype=np.float32), np.arange(GRID, dtype=np.float32),
                                           indexing="ij"))
    zero = np.zeros_like(i)
    corner = {(dx, dy): np.stack([i + dx, j + dy, zero], axis=1) for dx in (0, 1) for dy in (0, 1)}
    vertices = np.stack([corner[0, 0], corner[1, 0], corner[0, 1], corner[1, 0], corner[1, 1], corner[0, 1]],
                        axis=1).reshape(-1, 3)
    del i, j, zero, corner
    faces = np.arange(len(vertices), dtype=np.int32).reshape(-1, 3)
    bvh = trbvh.build(vertices, faces, builder="lbvh")
    return bvh, vertices, faces


def test_more_than_2_24_triangles_build_a_valid_bvh(grid_bvh):
    bvh, vertices, faces = grid_bvh
    num = 2 * GRID * GRID
    assert num > 2**24 and len(vertices) > 2**24
    assert bvh.stats["triangles"] == num and bvh.stats["skipped"] == 0
    arrays = bvh.to_numpy()
    children, start, count, prim_ids = arrays["children"], arrays["prim_start"], arrays["prim_count"], \
        arrays["prim_ids"]
    assert np.array_equal(np.bincount(prim_ids, minlength=num), np.ones(num)), "a triangle is not in one leaf"
    leaf = children[:, 0] < 0
    assert bvh.stats["nodes"] == len(children) and bvh.stats["leaves"] == int(leaf.sum())
    inner = children[~leaf]
    assert inner.min() > 0 and inner.max() < len(children)
    assert np.array_equal(np.bincount(inner.ravel(), minlength=len(children))[1:], np.ones(len(children) - 1)), \
        "a node has not exactly one parent"
    order = np.argsort(start[leaf], kind="stable")
    s, c = start[leaf][order], count[leaf][order]
    assert s[0] == 0 and np.array_equal(s[1:], s[:-1] + c[:-1]) and s[-1] + c[-1] == num, "leaves tile prim_ids"
    assert arrays["bounds"][0].tolist() == [[0, 0, 0], [GRID, GRID, 0]]
    assert len(children) <= 2 * num - 1


def test_more_than_2_24_triangles_are_hit_where_they_lie(grid_bvh):
    bvh = grid_bvh[0]
    rng = np.random.default_rng(16)
    cell = rng.integers(0, GRID * GRID, size=20_000)
    cell[:4] = [0, GRID * GRID - 1, GRID - 1, GRID * (GRID - 1)]  # the corners of the grid
    frac = rng.uniform(0.05, 0.45, size=(len(cell), 2))
    upper = rng.uniform(size=len(cell)) < 0.5  # the upper-right half of a cell is its second triangle
    frac[upper] = 1.0 - frac[upper]
    x, y = cell // GRID + frac[:, 0], cell % GRID + frac[:, 1]
    origins = np.stack([x, y, np.full_like(x, 3.0)], axis=1).astype(np.float32)
    directions = np.tile(np.float32([0, 0, -1]), (len(cell), 1))
    hits = bvh.intersect(origins, directions)
    assert np.array_equal(hits.prim, 2 * cell + upper) and np.all(hits.t == 3.0)


# --- input layouts ----------------------------------------------------------------------------------------------

def _layouts(vertices: np.ndarray, faces: np.ndarray):
    """(name, vertices, faces): the same mesh as other dtypes, orders, strides and views."""
    wide_v = np.zeros((len(vertices), 7), dtype=np.float32)
    wide_v[:, 2:5] = vertices
    wide_f = np.zeros((2 * len(faces), 3), dtype=np.int32)
    wide_f[::2] = faces
    return [
        ("fortran order", np.asfortranarray(vertices), np.asfortranarray(faces)),
        ("float64, int64", vertices.astype(np.float64), faces.astype(np.int64)),
        ("float64 fortran, uint32", np.asfortranarray(vertices, dtype=np.float64), faces.astype(np.uint32)),
        ("column views, strided rows", wide_v[:, 2:5], wide_f[::2]),
        ("transposed views", np.ascontiguousarray(vertices.T).T, np.ascontiguousarray(faces.T).T),
        ("negative strides", vertices[::-1, ::-1], faces[::-1]),
        ("float16-exact float64", vertices.astype(np.float16).astype(np.float64), faces.astype(np.int16)),
        ("lists", vertices.tolist(), faces.tolist()),
    ]


@every_config
def test_other_layouts_give_the_arrays_of_the_c_contiguous_float32_input(config):
    vertices, faces = random_mesh(1500, seed=17)
    vertices = vertices[: 3 * 1500]
    faces = np.random.default_rng(18).permutation(faces)  # shuffled rows: faces are not simply arange
    reference = {}
    for name, v, f in _layouts(vertices, faces):
        v32 = np.asarray(v, dtype=np.float32)
        key = v32.tobytes(), np.asarray(f, dtype=np.int64).tobytes()  # some layouts are meshes of their own
        if key not in reference:
            reference[key] = builds(np.ascontiguousarray(v32), np.ascontiguousarray(f, dtype=np.int32),
                                    config).to_numpy()
        expected = reference[key]
        got = builds(v, f, config).to_numpy()
        for key in expected:
            assert np.array_equal(got[key], expected[key]), f"{name}: {key} differs"
        assert_valid_bvh(got, v32, np.asarray(f, dtype=np.int64), allow_duplicates=splits(config))


def test_a_view_of_part_of_a_larger_buffer_reads_only_its_part():
    """Vertices as a view into the middle of a buffer whose other rows are NaN: nothing outside the view is read."""
    vertices, faces = random_mesh(500, seed=19)
    buffer = np.full((len(vertices) + 200, 3), np.nan, dtype=np.float32)
    buffer[100:-100] = vertices
    view = buffer[100:-100]
    assert not view.flags.owndata
    for config in CONFIGS:
        got, expected = builds(view, faces, config).to_numpy(), builds(vertices, faces, config).to_numpy()
        assert all(np.array_equal(got[k], expected[k]) for k in expected), config


# --- lifetime ---------------------------------------------------------------------------------------------------

@every_config
def test_a_bvh_stays_valid_after_the_callers_arrays_are_freed(config):
    vertices, faces = random_mesh(2000, seed=20)
    origins, directions = box_rays(trbvh.Mesh(vertices, faces), 5000, seed=21)
    v64, f64 = vertices.astype(np.float64), faces.astype(np.int64)  # converted, so the Bvh holds no reference
    freed = weakref.ref(v64), weakref.ref(f64)
    bvh = builds(v64, f64, config)
    expected = bvh.intersect(origins, directions)
    v64[:] = np.nan
    f64[:] = -1
    del v64, f64
    gc.collect()
    assert freed[0]() is None and freed[1]() is None, "the caller's arrays are still alive"
    got = bvh.intersect(origins, directions)
    assert expected.hit.mean() > 0.3
    assert np.array_equal(got.t, expected.t) and np.array_equal(got.prim, expected.prim)
    assert np.array_equal(bvh.occluded(origins, directions), expected.hit)
    assert_valid_bvh(bvh.to_numpy(), vertices, faces, allow_duplicates=splits(config))


def test_a_bvh_stays_valid_after_arrays_it_read_in_place_are_overwritten():
    """float32/int32 C-contiguous input is read without a copy; overwriting it afterwards changes nothing."""
    vertices, faces = random_mesh(2000, seed=22)
    origins, directions = box_rays(trbvh.Mesh(vertices, faces), 5000, seed=23)
    for config in CONFIGS:
        v, f = vertices.copy(), faces.copy()
        bvh = builds(v, f, config)
        expected, arrays = bvh.intersect(origins, directions), bvh.to_numpy()
        v[:] = np.nan
        f[:] = np.int32(2**31 - 1)
        got = bvh.intersect(origins, directions)
        assert np.array_equal(got.t, expected.t) and np.array_equal(got.prim, expected.prim), config
        assert all(np.array_equal(bvh.to_numpy()[k], arrays[k]) for k in arrays), config
