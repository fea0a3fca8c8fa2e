"""device="cuda": the whole build on the GPU gives the CPU's to_numpy() arrays bit for bit (LBVH, TRBVH, TRBVH
with pre-splitting) on every shared scene and on random meshes, and the trees are valid on their own."""

from __future__ import annotations

import numpy as np
import pytest

import trbvh
from bvh_checks import assert_valid_bvh
from conftest import load_scene, random_mesh

pytestmark = pytest.mark.skipif(not trbvh.cuda_available(),
                                reason="no CUDA device visible (or trbvh built without CUDA): GPU tests skipped")

CONFIGS = {
    "lbvh": dict(builder="lbvh"),
    "trbvh": dict(builder="trbvh"),
    "trbvh_split": dict(builder="trbvh", split_budget=0.3),
    "lbvh_split": dict(builder="lbvh", split_budget=0.3),
}


def assert_same_arrays(gpu: dict, cpu: dict) -> None:
    """Equal keys, dtypes, shapes and bits (bounds compared as raw words, so -0 and +0 differ)."""
    assert set(gpu) == set(cpu)
    for key, expected in cpu.items():
        got = gpu[key]
        assert got.dtype == expected.dtype and got.shape == expected.shape, key
        if expected.dtype == np.float32:
            got, expected = got.view(np.uint32), expected.view(np.uint32)
        mismatch = np.flatnonzero(got.ravel() != expected.ravel())
        assert mismatch.size == 0, f"{key}: {mismatch.size} elements differ, first at flat index {mismatch[:5]}"


def both(vertices, faces, **config):
    return (trbvh.build(vertices, faces, device="cuda", **config),
            trbvh.build(vertices, faces, device="cpu", **config))


@pytest.mark.parametrize("config", list(CONFIGS))
def test_gpu_arrays_equal_cpu_arrays_on_each_shared_scene(scene, config):
    name, mesh = scene
    gpu, cpu = both(mesh.vertices, mesh.faces, **CONFIGS[config])
    assert_same_arrays(gpu.to_numpy(), cpu.to_numpy())
    assert gpu.sah_cost() == cpu.sah_cost()


@pytest.mark.parametrize("config", list(CONFIGS))
@pytest.mark.parametrize("n", [1, 2, 3, 17, 1000, 100_000])
def test_gpu_arrays_equal_cpu_arrays_on_random_meshes(n, config):
    v, f = random_mesh(n, seed=n + 11)
    gpu, cpu = both(v, f, **CONFIGS[config])
    assert_same_arrays(gpu.to_numpy(), cpu.to_numpy())


@pytest.mark.parametrize("treelet_size", [3, 4, 5, 6, 7, 8])
def test_gpu_treelets_of_every_size_equal_cpu(treelet_size):
    mesh = trbvh.demo_scene(30_000)
    gpu, cpu = both(mesh.vertices, mesh.faces, builder="trbvh", treelet_size=treelet_size, gamma=treelet_size)
    assert_same_arrays(gpu.to_numpy(), cpu.to_numpy())


@pytest.mark.parametrize("params", [dict(rounds=1), dict(rounds=5, gamma_growth=1), dict(gamma=20, gamma_growth=3),
                                    dict(rounds=0), dict(ci=2.0, ct=0.5), dict(split_budget=1.0)])
def test_gpu_optimization_parameters_equal_cpu(params):
    v, f = random_mesh(20_000, seed=5, spread=30.0, size=2.0)
    gpu, cpu = both(v, f, builder="trbvh", **params)
    assert_same_arrays(gpu.to_numpy(), cpu.to_numpy())


@pytest.mark.parametrize("config", ["lbvh", "trbvh", "trbvh_split"])
def test_gpu_tree_is_valid_on_its_own(config):
    mesh = trbvh.demo_scene(50_000)
    bvh = trbvh.build(mesh.vertices, mesh.faces, device="cuda", **CONFIGS[config])
    assert_valid_bvh(bvh.to_numpy(), mesh.vertices, mesh.faces, allow_duplicates="split" in config)


def test_gpu_dragon_trbvh_is_valid_and_better_than_lbvh():
    mesh = load_scene("dragon")
    lbvh = trbvh.build(mesh.vertices, mesh.faces, device="cuda", builder="lbvh")
    tr = trbvh.build(mesh.vertices, mesh.faces, device="cuda", builder="trbvh")
    assert_valid_bvh(tr.to_numpy(), mesh.vertices, mesh.faces)
    assert tr.sah_cost() < lbvh.sah_cost()


@pytest.mark.parametrize("config", ["lbvh", "trbvh", "trbvh_split"])
def test_one_leaf_of_ten_thousand_copies_equals_cpu(config):
    """Identical triangles collapse into one leaf of 10,000 references: the large-leaf path (CUB segmented sort)."""
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=np.float32)
    f = np.tile(np.array([[0, 1, 2]], dtype=np.int32), (10_000, 1))
    gpu, cpu = both(v, f, **CONFIGS[config])
    assert_same_arrays(gpu.to_numpy(), cpu.to_numpy())


def test_heavily_split_large_triangles_equal_cpu():
    """64 large triangles among 10,000 small ones with a budget of 8 splits a triangle: the large ones take 672 to
    1,887 splits each, so the two warps that fetch them fill their pools (more launches take the overflow) and
    hand tasks to the warps that wait."""
    rng = np.random.default_rng(7)
    big = rng.uniform(-100, 100, size=(64, 3, 3))
    small = rng.uniform(-100, 100, size=(10_000, 1, 3)) + rng.normal(scale=0.01, size=(10_000, 3, 3))
    v = np.concatenate([big, small]).astype(np.float32).reshape(-1, 3)
    f = np.arange(len(v), dtype=np.int32).reshape(-1, 3)
    gpu, cpu = both(v, f, builder="trbvh", split_budget=8.0)
    assert gpu.stats["split_references"] == cpu.stats["split_references"] > 80_000
    assert_same_arrays(gpu.to_numpy(), cpu.to_numpy())


def test_all_equal_centroids_equal_cpu():
    rng = np.random.default_rng(5)
    base = rng.normal(size=(4096, 3, 3))
    base -= base.mean(axis=1, keepdims=True)
    v = base.reshape(-1, 3).astype(np.float32)
    f = np.arange(3 * 4096, dtype=np.int32).reshape(-1, 3)
    gpu, cpu = both(v, f, builder="trbvh")
    assert_same_arrays(gpu.to_numpy(), cpu.to_numpy())


def test_empty_mesh_gives_empty_gpu_bvh():
    bvh = trbvh.build(np.zeros((0, 3), np.float32), np.zeros((0, 3), np.int32), device="cuda")
    arrays = bvh.to_numpy()
    assert arrays["bounds"].shape == (0, 2, 3) and arrays["prim_ids"].size == 0
    assert bvh.sah_cost() == 0.0


def test_gpu_stats_match_cpu_and_time_every_stage():
    mesh = trbvh.demo_scene(20_000)
    gpu, cpu = both(mesh.vertices, mesh.faces, builder="trbvh", split_budget=0.2)
    g, c = gpu.stats, cpu.stats
    for key in ("builder", "triangles", "nodes", "leaves", "references", "split_references", "depth"):
        assert g[key] == c[key], key
    assert {"references", "presplit", "morton", "sort", "hierarchy", "fit", "optimize", "collapse"} <= set(g["times_ms"])
    assert all(ms >= 0 for ms in g["times_ms"].values())


def test_gpu_builds_are_repeatable():
    mesh = trbvh.demo_scene(40_000)
    a = trbvh.build(mesh.vertices, mesh.faces, device="cuda", split_budget=0.3).to_numpy()
    b = trbvh.build(mesh.vertices, mesh.faces, device="cuda", split_budget=0.3).to_numpy()
    assert_same_arrays(a, b)


def test_builders_without_a_gpu_form_are_refused():
    v, f = random_mesh(10)
    with pytest.raises(ValueError, match="no CUDA implementation"):
        trbvh.build(v, f, device="cuda", builder="sweep_sah")
