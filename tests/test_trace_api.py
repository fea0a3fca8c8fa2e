"""Bvh.intersect / Bvh.occluded: results against a float64 brute force, the (N, 6) form, per-ray intervals, rays
that must miss, empty and tiny BVHs, concurrency, and the checks of bad arguments."""

from __future__ import annotations

import shutil
import subprocess
import threading
from pathlib import Path

import numpy as np
import pytest

import trbvh
from conftest import random_mesh
from rays import box_rays, brute_force_closest, disagreements, nested_triangle_chain


@pytest.fixture(scope="module")
def soup():
    """500 random triangles, their BVH, and 4,000 rays inside their box."""
    vertices, faces = random_mesh(500, seed=3)
    mesh = trbvh.Mesh(vertices, faces)
    origins, directions = box_rays(mesh, 4000, seed=7)
    return vertices, faces, trbvh.build(vertices, faces), origins, directions


def two_squares():
    """Two unit squares facing +z, at z = 0 (triangles 0, 1) and z = 1 (triangles 2, 3)."""
    quad = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], dtype=np.float32)
    vertices = np.concatenate([quad, quad + np.float32([0, 0, 1])])
    faces = np.array([[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7]], dtype=np.int32)
    return vertices, faces


def test_closest_hits_match_a_float64_brute_force(soup):
    vertices, faces, bvh, origins, directions = soup
    hits = bvh.intersect(origins, directions)
    t_ref, prim_ref = brute_force_closest(vertices, faces, origins, directions)
    assert 0.2 < np.isfinite(t_ref).mean() < 0.9
    assert disagreements(hits.t, t_ref).sum() == 0
    assert (hits.prim == prim_ref).mean() > 0.999


def test_hits_have_the_documented_types_and_miss_values(soup):
    _, _, bvh, origins, directions = soup
    hits = bvh.intersect(origins, directions)
    assert isinstance(hits, trbvh.Hits) and len(hits) == len(origins)
    for name, dtype in (("t", np.float32), ("prim", np.int32), ("u", np.float32), ("v", np.float32)):
        field = getattr(hits, name)
        assert field.dtype == dtype and field.shape == (len(origins),), name
    miss = ~hits.hit
    assert miss.any() and hits.hit.any()
    assert np.all(np.isinf(hits.t[miss])) and np.all(hits.prim[miss] == -1)
    assert np.all(hits.u[miss] == 0) and np.all(hits.v[miss] == 0)


def test_barycentrics_give_the_hit_point(soup):
    vertices, faces, bvh, origins, directions = soup
    hits = bvh.intersect(origins, directions)
    h = hits.hit
    corners = vertices[faces[hits.prim[h]]].astype(np.float64)
    u, v = hits.u[h, None].astype(np.float64), hits.v[h, None].astype(np.float64)
    on_triangle = (1 - u - v) * corners[:, 0] + u * corners[:, 1] + v * corners[:, 2]
    on_ray = origins[h] + hits.t[h, None].astype(np.float64) * directions[h]
    assert np.all(u >= 0) and np.all(v >= 0) and np.all(u + v <= 1 + 1e-6)
    assert np.abs(on_triangle - on_ray).max() < 1e-3


def test_occluded_is_whether_intersect_hits(soup):
    _, _, bvh, origins, directions = soup
    assert np.array_equal(bvh.occluded(origins, directions), bvh.intersect(origins, directions).hit)


def test_rays_as_one_n_by_6_array_give_the_same_hits(soup):
    _, _, bvh, origins, directions = soup
    separate = bvh.intersect(origins, directions)
    joined = bvh.intersect(np.concatenate([origins, directions], axis=1))
    for name in ("t", "prim", "u", "v"):
        assert np.array_equal(getattr(separate, name), getattr(joined, name)), name
    assert np.array_equal(bvh.occluded(np.hstack([origins, directions])), separate.hit)


def test_float64_and_strided_inputs_are_accepted(soup):
    _, _, bvh, origins, directions = soup
    expected = bvh.intersect(origins, directions)
    wide = np.zeros((len(origins), 7))
    wide[:, 1:4], wide[:, 4:7] = origins, directions
    got = bvh.intersect(wide[:, 1:4], wide[:, 4:7])
    assert np.array_equal(got.t, expected.t) and np.array_equal(got.prim, expected.prim)


def test_tmax_stops_short_of_a_hit_and_tmin_skips_past_one():
    vertices, faces = two_squares()
    bvh = trbvh.build(vertices, faces)
    origins = np.array([[0.3, 0.6, -1.0]] * 4, dtype=np.float32)
    directions = np.array([[0, 0, 1]] * 4, dtype=np.float32)
    tmin = np.array([0.0, 1.5, 0.0, 2.5], dtype=np.float32)
    tmax = np.array([np.inf, np.inf, 0.5, np.inf], dtype=np.float32)
    hits = bvh.intersect(origins, directions, tmin=tmin, tmax=tmax)
    assert hits.t.tolist() == [1.0, 2.0, np.inf, np.inf]
    assert hits.prim[0] in (0, 1) and hits.prim[1] in (2, 3) and hits.prim[2] == hits.prim[3] == -1
    assert bvh.occluded(origins, directions, tmin=tmin, tmax=tmax).tolist() == [True, True, False, False]
    scalar = bvh.intersect(origins, directions, tmin=1.5, tmax=3.0)
    assert scalar.t.tolist() == [2.0] * 4


def test_interval_ends_are_inclusive():
    vertices, faces = two_squares()
    bvh = trbvh.build(vertices, faces)
    o, d = np.float32([[0.3, 0.6, -1.0]]), np.float32([[0, 0, 1]])
    assert bvh.intersect(o, d, tmax=1.0).t[0] == 1.0
    assert bvh.intersect(o, d, tmin=1.0).t[0] == 1.0


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_rays_with_nan_or_infinite_components_miss(soup, bad):
    _, _, bvh, origins, directions = soup
    expected = bvh.intersect(origins, directions)
    o, d = origins.copy(), directions.copy()
    rows = np.arange(0, 600, 100)
    for k, row in enumerate(rows):
        (o if k % 2 else d)[row, k % 3] = bad
    hits = bvh.intersect(o, d)
    assert np.all(hits.prim[rows] == -1) and np.all(np.isinf(hits.t[rows]))
    assert not bvh.occluded(o, d)[rows].any()
    keep = np.setdiff1d(np.arange(len(o)), rows)
    assert np.array_equal(hits.t[keep], expected.t[keep])


def test_zero_directions_and_bad_intervals_miss(soup):
    _, _, bvh, origins, directions = soup
    d = directions.copy()
    d[:10] = 0.0
    d[5:10] *= -1.0  # -0.0
    tmin = np.zeros(len(d), dtype=np.float32)
    tmax = np.full(len(d), np.inf, dtype=np.float32)
    tmin[10:15], tmax[15:20], tmin[20:25], tmax[20:25] = np.nan, np.nan, 2.0, 1.0
    hits = bvh.intersect(origins, d, tmin=tmin, tmax=tmax)
    assert np.all(hits.prim[:25] == -1)
    assert not bvh.occluded(origins, d, tmin=tmin, tmax=tmax)[:25].any()


def test_axis_parallel_rays_along_box_planes_hit():
    """Directions with zero components make slab distances 0·inf = NaN on the planes through the origin; the
    slab test must treat them as unconstrained."""
    vertices, faces = two_squares()
    bvh = trbvh.build(vertices, faces)
    origins = np.float32([[0.0, 0.5, -1.0], [1.0, 0.0, -1.0], [0.5, 0.5, 0.5], [0.0, 0.0, 2.0]])
    directions = np.float32([[0, 0, 1], [0, 0, 1], [0, 0, -1], [0, 0, -1]])
    hits = bvh.intersect(origins, directions)
    assert hits.t.tolist() == [1.0, 1.0, 0.5, 1.0]


def test_an_empty_bvh_misses_everything():
    bvh = trbvh.build(np.zeros((0, 3), np.float32), np.zeros((0, 3), np.int32))
    o, d = box_rays(trbvh.Mesh(np.float32([[0, 0, 0], [1, 1, 1]]), np.zeros((0, 3), np.int32)), 100)
    hits = bvh.intersect(o, d)
    assert np.all(hits.prim == -1) and np.all(np.isinf(hits.t))
    assert not bvh.occluded(o, d).any()
    assert len(bvh.intersect(np.zeros((0, 6), np.float32))) == 0


def test_a_single_triangle_bvh_is_traced():
    vertices = np.float32([[0, 0, 0], [1, 0, 0], [0, 1, 0]])
    bvh = trbvh.build(vertices, np.int32([[0, 1, 2]]))
    hits = bvh.intersect(np.float32([[0.25, 0.25, 1], [0.75, 0.75, 1]]), np.float32([[0, 0, -1], [0, 0, -1]]))
    assert hits.prim.tolist() == [0, -1] and hits.t[0] == 1.0
    assert hits.u[0] == 0.25 and hits.v[0] == 0.25


def test_zero_area_triangles_are_never_hit():
    """A repeated corner, three collinear corners, one point: rays aimed right at them from many sides miss."""
    vertices = np.float32([[0, 0, 0], [1, 1, 1], [1, 1, 1],
                           [3, 0, 0], [4, 2, 3], [5, 4, 6],
                           [7, 7, 7], [7, 7, 7], [7, 7, 7]])
    faces = np.arange(9, dtype=np.int32).reshape(3, 3)
    bvh = trbvh.build(vertices, faces)
    targets = np.repeat(np.float32([[0.5, 0.5, 0.5], [3.5, 1, 1.5], [4, 2, 3], [7, 7, 7]]), 1000, axis=0)
    directions = np.random.default_rng(0).normal(size=targets.shape).astype(np.float32)
    origins = (targets - directions).astype(np.float32)
    assert not bvh.occluded(origins, directions).any()


def test_the_bvh_keeps_its_own_copy_of_the_geometry(soup):
    vertices, faces, _, origins, directions = soup
    v, f = vertices.copy(), faces.copy()
    bvh = trbvh.build(v, f)
    expected = bvh.intersect(origins, directions)
    v[:] = 0.0
    f[:] = 0
    del v, f
    got = bvh.intersect(origins, directions)
    assert np.array_equal(got.t, expected.t) and np.array_equal(got.prim, expected.prim)


def test_a_tree_deeper_than_a_small_stack_is_traced():
    """A chain of nested triangles (rays.nested_triangle_chain): rays from above hit the larger ones; rays in the
    plane pass through every box of the chain and hit nothing edge-on."""
    vertices, faces, origins, directions = nested_triangle_chain()
    bvh = trbvh.build(vertices, faces, builder="trbvh")
    if bvh.stats["depth"] <= 64:
        pytest.skip(f"the builder made a tree of depth {bvh.stats['depth']} only")
    hits = bvh.intersect(origins, directions)
    t_ref, prim_ref = brute_force_closest(vertices, faces, origins, directions)
    assert np.array_equal(hits.prim, prim_ref) and disagreements(hits.t, t_ref).sum() == 0
    assert hits.hit[:-4].all()


def test_thread_counts_give_identical_hits(soup):
    _, _, bvh, origins, directions = soup
    one = bvh.intersect(origins, directions, threads=1)
    two = bvh.intersect(origins, directions, threads=2)
    for name in ("t", "prim", "u", "v"):
        assert np.array_equal(getattr(one, name), getattr(two, name)), name
    assert np.array_equal(bvh.occluded(origins, directions, threads=1), bvh.occluded(origins, directions, threads=2))


def test_two_python_threads_tracing_one_bvh_get_the_answers_of_one():
    vertices, faces = random_mesh(20_000, seed=11)
    bvh = trbvh.build(vertices, faces)
    origins, directions = box_rays(trbvh.Mesh(vertices, faces), 100_000, seed=12)
    expected = bvh.intersect(origins, directions, threads=1)
    expected_any = bvh.occluded(origins, directions, threads=1)
    start = threading.Barrier(2)
    results = [None, None]

    def work(slot):
        start.wait()
        results[slot] = [(bvh.intersect(origins, directions), bvh.occluded(origins, directions)) for _ in range(3)]

    threads = [threading.Thread(target=work, args=(k,)) for k in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for runs in results:
        for hits, any_hit in runs:
            assert np.array_equal(hits.t, expected.t) and np.array_equal(hits.prim, expected.prim)
            assert np.array_equal(any_hit, expected_any)


@pytest.mark.parametrize("args, message", [
    ((np.zeros((4, 3)), np.zeros((4, 2))), "directions"),
    ((np.zeros((4, 2)), np.zeros((4, 3))), "origins"),
    ((np.zeros((4, 3)), np.zeros((5, 3))), "directions"),
    ((np.zeros((4, 5)),), "rays"),
    ((np.zeros(6),), "rays"),
])
def test_badly_shaped_rays_raise_value_error_naming_the_array(soup, args, message):
    bvh = soup[2]
    with pytest.raises(ValueError, match=message):
        bvh.intersect(*args)
    with pytest.raises(ValueError, match=message):
        bvh.occluded(*args)


@pytest.mark.parametrize("args, message", [
    ((np.zeros((4, 3), dtype=complex), np.zeros((4, 3))), "origins"),
    ((np.zeros((4, 3)), np.full((4, 3), "x")), "directions"),
    ((np.zeros((4, 3), dtype=np.int64), np.zeros((4, 3))), "origins"),
    (([[0, 0], [0]],), "rays"),
])
def test_rays_of_bad_dtype_raise_type_error_naming_the_array(soup, args, message):
    with pytest.raises(TypeError, match=message):
        soup[2].intersect(*args)


def test_bad_intervals_and_thread_counts_raise(soup):
    bvh = soup[2]
    o, d = np.zeros((4, 3), np.float32), np.ones((4, 3), np.float32)
    with pytest.raises(ValueError, match="tmin"):
        bvh.intersect(o, d, tmin=np.zeros(3))
    with pytest.raises(ValueError, match="tmax"):
        bvh.occluded(o, d, tmax=np.zeros((4, 1)))
    with pytest.raises(TypeError, match="tmax"):
        bvh.intersect(o, d, tmax="far")
    with pytest.raises(TypeError, match="tmin"):
        bvh.intersect(o, d, tmin=True)
    with pytest.raises(ValueError, match="threads"):
        bvh.intersect(o, d, threads=0)
    with pytest.raises(TypeError, match="threads"):
        bvh.occluded(o, d, threads=1.5)
    with pytest.raises(ValueError, match=f"threads: must be at most {trbvh._core.MAX_THREADS}"):
        bvh.intersect(o, d, threads=10**6)  # OpenMP would try to start them all


@pytest.mark.skipif(shutil.which("nvcc") is None, reason="nvcc not found")
def test_ray_queries_compile_as_device_code_for_sm90(tmp_path):
    source = Path(__file__).resolve().parent / "cuda" / "trace_check.cu"
    cmd = ["nvcc", "-arch=sm_90", "-x", "cu", "-std=c++17", "-fmad=false",
           "-I", str(Path(__file__).resolve().parents[1] / "cpp" / "include"), "-c", str(source),
           "-o", str(tmp_path / "trace_check.o")]
    result = subprocess.run(cmd, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert "warning" not in result.stderr.lower(), result.stderr
