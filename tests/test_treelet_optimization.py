"""The §4.6 optimization loop and the trbvh builder: valid trees, SAH that only falls, below LBVH on every shared
scene, the paper's DRAGON figure, and the same arrays at any thread count and in either treelet form."""

from __future__ import annotations

import numpy as np
import pytest

import trbvh
from trbvh import _core

from bvh_checks import assert_valid_bvh, sah_cost_float64
from conftest import load_scene, random_mesh

CI, CT = np.float32(1.2), np.float32(1.0)
_builds: dict = {}


def cached_build(name: str, builder: str):
    """One build per (scene, builder) for the whole module: the scene tests share them."""
    if (name, builder) not in _builds:
        mesh = load_scene(name)
        _builds[name, builder] = trbvh.build(mesh.vertices, mesh.faces, builder=builder)
    return _builds[name, builder]


def assert_arrays_equal(a: dict, b: dict):
    assert a.keys() == b.keys()
    for key in a:
        assert a[key].tobytes() == b[key].tobytes(), key


def assert_fitted(tree: dict):
    """The intermediate tree is linked both ways and every internal node holds exactly what a bottom-up refit
    gives: box = union of the children's, area = its half area, N = sum, C = Eq. 2, all in float32."""
    left, right, parent = tree["left"], tree["right"], tree["parent"]
    box, area, count, cost = tree["box"], tree["area"], tree["count"], tree["cost"]
    inner = np.arange(left.size)
    assert parent[0] == -1
    assert np.all(parent[left] == inner) and np.all(parent[right] == inner)
    assert np.array_equal(np.sort(np.concatenate([left, right])), np.arange(1, parent.size))
    np.testing.assert_array_equal(box[inner, 0], np.minimum(box[left, 0], box[right, 0]))
    np.testing.assert_array_equal(box[inner, 1], np.maximum(box[left, 1], box[right, 1]))
    d = box[:, 1] - box[:, 0]
    half = (d[:, 0] * d[:, 1] + d[:, 1] * d[:, 2]) + d[:, 2] * d[:, 0]
    np.testing.assert_array_equal(area, half)
    np.testing.assert_array_equal(count[inner], count[left] + count[right])
    inner_cost = (CI * area[inner] + cost[left]) + cost[right]
    leaf_cost = CT * area[inner] * count[inner].astype(np.float32)
    np.testing.assert_array_equal(cost[inner], np.where(leaf_cost <= inner_cost, leaf_cost, inner_cost))


def test_optimized_intermediate_tree_is_linked_and_fitted():
    v, f = random_mesh(3000, seed=1)
    assert_fitted(_core.optimized_tree(v, f, threads=2))


@pytest.mark.parametrize("n", [3, 5, 8])
def test_trbvh_gives_a_valid_bvh_for_every_treelet_size(n):
    v, f = random_mesh(2000, seed=n)
    bvh = trbvh.build(v, f, builder="trbvh", treelet_size=n, gamma=n)
    assert_valid_bvh(bvh.to_numpy(), v, f)
    assert bvh.sah_cost() == pytest.approx(sah_cost_float64(bvh.to_numpy()), rel=1e-5)


@pytest.mark.parametrize("m", [0, 1, 2, 3, 7, 8, 20])
def test_trbvh_handles_tiny_meshes(m):
    v, f = random_mesh(m, seed=m)
    bvh = trbvh.build(v, f, builder="trbvh")
    assert_valid_bvh(bvh.to_numpy(), v, f)


def test_sah_never_rises_from_round_to_round():
    mesh = load_scene("bunny")
    costs = [trbvh.build(mesh.vertices, mesh.faces, rounds=r).sah_cost() for r in range(4)]
    assert costs == sorted(costs, reverse=True) and costs[0] > costs[-1]
    assert costs[0] == pytest.approx(trbvh.build(mesh.vertices, mesh.faces, builder="lbvh").sah_cost(), rel=1e-12)


def test_root_cost_never_rises_from_round_to_round_on_random_triangles():
    v, f = random_mesh(5000, seed=5, size=3.0)
    roots = [float(_core.optimized_tree(v, f, rounds=r)["cost"][0]) for r in range(5)]
    assert roots == sorted(roots, reverse=True) and roots[0] > roots[-1]


def test_trbvh_sah_is_below_lbvh_on_every_shared_scene(scene):
    name, mesh = scene
    trbvh_bvh = cached_build(name, "trbvh")
    if name != "dragon":  # the validity check alone takes seconds on DRAGON's 871K triangles
        assert_valid_bvh(trbvh_bvh.to_numpy(), mesh.vertices, mesh.faces)
    assert trbvh_bvh.sah_cost() < cached_build(name, "lbvh").sah_cost()


def test_dragon_sah_is_within_one_and_a_half_percent_of_the_paper():
    assert cached_build("dragon", "trbvh").sah_cost() == pytest.approx(60.41, rel=0.015)  # Table 3


@pytest.mark.parametrize("name", ["sponza", "sibenik"])
def test_architectural_scenes_beat_embree_binned_sah(name):
    embree_binned = {"sponza": 77.6, "sibenik": 54.5}  # ../shared/scenes/README.md
    assert cached_build(name, "trbvh").sah_cost() < embree_binned[name]


def test_same_arrays_at_any_thread_count():
    mesh = load_scene("sponza")
    one = trbvh.build(mesh.vertices, mesh.faces, threads=1).to_numpy()
    for threads in (2, 3):
        assert_arrays_equal(one, trbvh.build(mesh.vertices, mesh.faces, threads=threads).to_numpy())
    assert_arrays_equal(one, cached_build("sponza", "trbvh").to_numpy())


def test_every_form_rebuilds_the_same_tree():
    mesh = load_scene("sibenik")
    batch = _core.optimized_tree(mesh.vertices, mesh.faces, form="batch")
    assert_arrays_equal(batch, _core.optimized_tree(mesh.vertices, mesh.faces, form="one_thread"))
    assert_arrays_equal(batch, _core.optimized_tree(mesh.vertices, mesh.faces, form="warp", threads=1))
    assert_fitted(batch)


@pytest.mark.parametrize("n", [3, 7, 8])
def test_every_form_rebuilds_the_same_tree_on_random_triangles(n):
    v, f = random_mesh(4000, seed=10 + n, size=2.0)
    batch = _core.optimized_tree(v, f, treelet_size=n, gamma=n, rounds=2)
    for form in ("one_thread", "warp"):
        assert_arrays_equal(batch, _core.optimized_tree(v, f, treelet_size=n, gamma=n, rounds=2, form=form))


def test_trbvh_is_the_default_builder():
    v, f = random_mesh(100)
    assert trbvh.build(v, f).stats["builder"] == "trbvh"
    assert "optimize" in trbvh.build(v, f).stats["times_ms"]
    assert trbvh.BUILDERS[0] == "trbvh"


@pytest.mark.parametrize("n", [-1, 0, 2, 9, 16])
def test_treelet_size_outside_3_to_8_is_refused(n):
    v, f = random_mesh(100)
    with pytest.raises(ValueError, match="treelet_size"):
        trbvh.build(v, f, builder="trbvh", treelet_size=n, gamma=max(n, 7))


def test_rounds_zero_gives_the_lbvh_tree():
    v, f = random_mesh(1000, seed=2)
    assert_arrays_equal(trbvh.build(v, f, rounds=0).to_numpy(), trbvh.build(v, f, builder="lbvh").to_numpy())
