"""The LBVH builder (Karras 2012 hierarchy + Eq. 2 leaf collapse): validity, SAH, determinism, degenerate input."""

import numpy as np
import pytest

import trbvh
from trbvh import _core
from bvh_checks import assert_valid_bvh, sah_cost_float64
from conftest import load_scene, random_mesh


def build_lbvh(vertices, faces, **kw):
    return trbvh.build(vertices, faces, builder="lbvh", **kw)


@pytest.mark.parametrize("n", [1, 2, 3, 17, 1000])
def test_tree_is_valid_on_random_meshes(n):
    v, f = random_mesh(n, seed=n)
    assert_valid_bvh(build_lbvh(v, f).to_numpy(), v, f)


def test_tree_is_valid_on_each_shared_scene(scene):
    name, mesh = scene
    bvh = build_lbvh(mesh.vertices, mesh.faces)
    assert_valid_bvh(bvh.to_numpy(), mesh.vertices, mesh.faces)


@pytest.mark.parametrize("n", [1, 50, 5000])
def test_sah_cost_matches_float64_recomputation(n):
    v, f = random_mesh(n, seed=7)
    bvh = build_lbvh(v, f)
    assert bvh.sah_cost() == pytest.approx(sah_cost_float64(bvh.to_numpy()), rel=1e-5)


def test_sah_cost_honours_configured_constants():
    v, f = random_mesh(3000, seed=3)
    bvh = build_lbvh(v, f, ci=2.0, ct=0.5)
    assert bvh.sah_cost() == pytest.approx(sah_cost_float64(bvh.to_numpy(), ci=2.0, ct=0.5), rel=1e-5)


def test_dragon_lbvh_sah_reproduces_the_paper():
    """Table 3 gives LBVH (with the Eq. 2 collapse) an SAH of 70.00 on DRAGON."""
    mesh = load_scene("dragon")
    sah = build_lbvh(mesh.vertices, mesh.faces).sah_cost()
    assert sah == pytest.approx(70.00, rel=0.015)


def test_identical_arrays_for_one_and_two_threads():
    mesh = trbvh.demo_scene(50_000)
    a = build_lbvh(mesh.vertices, mesh.faces, threads=1).to_numpy()
    b = build_lbvh(mesh.vertices, mesh.faces, threads=2).to_numpy()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


def test_ten_thousand_copies_of_one_triangle_build_shallow():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=np.float32)
    f = np.tile(np.array([[0, 1, 2]], dtype=np.int32), (10_000, 1))
    bvh = build_lbvh(v, f)
    assert_valid_bvh(bvh.to_numpy(), v, f)
    assert bvh.stats["depth"] <= 20


def test_all_equal_centroids_build_shallow():
    """Triangles of different sizes sharing one centroid: every Morton code is equal, the index breaks ties."""
    rng = np.random.default_rng(5)
    n = 4096
    base = rng.normal(size=(n, 3, 3))
    base -= base.mean(axis=1, keepdims=True)
    v = base.reshape(-1, 3).astype(np.float32)
    f = np.arange(3 * n, dtype=np.int32).reshape(-1, 3)
    bvh = build_lbvh(v, f)
    assert_valid_bvh(bvh.to_numpy(), v, f)
    assert bvh.stats["depth"] <= 2 * int(np.log2(n)) + 2


def test_empty_mesh_gives_empty_bvh():
    bvh = build_lbvh(np.zeros((0, 3), np.float32), np.zeros((0, 3), np.int32))
    arrays = bvh.to_numpy()
    assert arrays["bounds"].shape == (0, 2, 3) and arrays["prim_ids"].size == 0
    assert bvh.sah_cost() == 0.0
    assert bvh.stats["nodes"] == 0


def test_single_triangle_is_a_single_leaf():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=np.float32)
    f = np.array([[0, 1, 2]], dtype=np.int32)
    bvh = build_lbvh(v, f)
    arrays = bvh.to_numpy()
    assert_valid_bvh(arrays, v, f)
    assert arrays["children"].tolist() == [[-1, -1]]
    assert bvh.sah_cost() == pytest.approx(1.0)


def test_stats_report_the_tree_and_stage_times():
    v, f = random_mesh(500, seed=2)
    s = build_lbvh(v, f).stats
    assert s["builder"] == "lbvh" and s["triangles"] == 500 and s["references"] == 500
    assert s["leaves"] <= 500 and s["nodes"] == 2 * s["leaves"] - 1
    assert {"morton", "sort", "subtrees", "top"} <= set(s["times_ms"])
    assert all(t >= 0 for t in s["times_ms"].values())


def _same_arrays(a, b):
    a, b = a.to_numpy(), b.to_numpy()
    assert a.keys() == b.keys()
    for key in a:
        np.testing.assert_array_equal(a[key], b[key], err_msg=key)


@pytest.mark.parametrize("split_budget", [0.0, 0.5])
@pytest.mark.parametrize("n,seed", [(1, 0), (2, 1), (3, 2), (4095, 3), (4096, 4), (30_000, 5)])
def test_subtree_pass_equals_the_intermediate_tree_and_collapse(n, seed, split_budget):
    """The plain LBVH is built, fitted and collapsed by subtrees; TRBVH with no rounds takes the other road, the
    intermediate tree (Karras 2012's node by node search), the fit and the leaf collapse. Both must agree."""
    v, f = random_mesh(n, seed=seed)
    kw = dict(split_budget=split_budget, threads=2)
    _same_arrays(build_lbvh(v, f, **kw), trbvh.build(v, f, builder="trbvh", rounds=0, **kw))


def test_subtree_pass_equals_the_intermediate_tree_on_repeated_keys_and_a_collapsed_top():
    """Duplicate Morton codes (a coarse grid of repeated triangles) and 10,000 copies of one triangle, which
    Eq. 2 collapses into one leaf above the subtrees."""
    rng = np.random.default_rng(11)
    cells = rng.integers(0, 8, size=(20_000, 3)).astype(np.float32)
    tri = np.array([[0, 0, 0], [0.5, 0, 0], [0, 0.5, 0]], np.float32)
    v = (cells[:, None, :] + tri[None]).reshape(-1, 3)
    f = np.arange(len(v), dtype=np.int32).reshape(-1, 3)
    copies_v = tri
    copies_f = np.zeros((10_000, 3), np.int32) + np.array([0, 1, 2], np.int32)
    for vertices, faces in [(v, f), (copies_v, copies_f)]:
        for ci, ct in [(1.2, 1.0), (0.01, 1.0), (1.2, 50.0)]:
            kw = dict(ci=ci, ct=ct, threads=2)
            other_road = trbvh.build(vertices, faces, builder="trbvh", rounds=0, **kw)
            _same_arrays(build_lbvh(vertices, faces, **kw), other_road)


@pytest.mark.parametrize("split_budget", [0.0, 0.3])
def test_subtree_pass_equals_the_intermediate_tree_on_each_shared_scene(scene, split_budget):
    """With pre-splits, pieces of one triangle merged within a leaf shift the references of every subtree to
    its right."""
    name, mesh = scene
    other_road = trbvh.build(mesh.vertices, mesh.faces, builder="trbvh", rounds=0, split_budget=split_budget)
    _same_arrays(build_lbvh(mesh.vertices, mesh.faces, split_budget=split_budget), other_road)


@pytest.mark.parametrize("n,grid", [(2, 0), (3, 0), (5000, 0), (20_000, 0), (20_000, 6)])
def test_cpu_tree_is_karras_2012s_tree(n, grid):
    """The CPU builds the tree by subtrees (a Cartesian tree of the adjacent keys' δ); the CUDA backend searches
    node by node as Karras 2012 does. The intermediate tree (no treelet rounds) must be the same, id for id,
    also with repeated keys (triangles snapped to a coarse grid)."""
    v, f = random_mesh(n, seed=n + grid)
    if grid:
        v = np.round(v * grid) / grid
    tri = v[f]
    lo, hi = tri.min(axis=1), tri.max(axis=1)
    centroid2 = (lo + hi).astype(np.float32)
    codes = _core.morton_codes(centroid2, centroid2.min(axis=0), centroid2.max(axis=0))
    order = np.argsort(codes, kind="stable")
    left, right = _core.karras_children(codes[order])
    tree = _core.optimized_tree(v, f, rounds=0, threads=2)
    np.testing.assert_array_equal(tree["left"], left)
    np.testing.assert_array_equal(tree["right"], right)
