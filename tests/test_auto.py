"""builder="auto": its choices against the crossover model, the calibration cache, and bad arguments."""

import json
import math

import numpy as np
import pytest

import trbvh
from trbvh import auto, calibration
from trbvh.benchmark import machine
from trbvh.crossover import best_at, best_ranges

# A calibration whose crossovers are known: on its own scene LBVH wins below 9M rays per frame, TRBVH up to 38M,
# TRBVH with splits up to 9.6G, SBVH beyond (SweepSAH is never best: TRBVH with splits traces faster).
HAND_MADE = {
    "lbvh": {"build_s": 0.010, "rays_per_s": 1.0e8},
    "trbvh": {"build_s": 0.040, "rays_per_s": 1.5e8},
    "trbvh_split": {"build_s": 0.070, "rays_per_s": 1.7e8},
    "sweep_sah": {"build_s": 2.000, "rays_per_s": 1.6e8},
    "sbvh": {"build_s": 6.000, "rays_per_s": 1.9e8},
}


@pytest.fixture(autouse=True)
def cache_dir(tmp_path, monkeypatch):
    """Every test gets its own empty calibration cache."""
    monkeypatch.setenv("TRBVH_CACHE_DIR", str(tmp_path / "cache"))
    return tmp_path / "cache"


def write_calibration(candidates=HAND_MADE, triangles=100_000, **overrides):
    data = {"schema": calibration.SCHEMA, "device": "cpu", "version": calibration.library_version(),
            "machine": machine(), "created": "2026-01-01T00:00:00", "triangles": triangles,
            "candidates": candidates} | overrides
    path = calibration.cache_path("cpu")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(data))
    return path


def small_mesh():
    return trbvh.demo_scene(3000)


def test_choices_follow_the_crossover_model_over_k():
    write_calibration()
    candidates = auto.predicted_candidates(calibration.calibration_for("cpu"), 100_000)
    names = [r.name for r in best_ranges(candidates)]
    assert names == ["lbvh", "trbvh", "trbvh_split", "sbvh"]
    seen = []
    for k in np.logspace(4, 12, 33):
        builder, budget, why = auto.choose(100_000, k)
        expected = best_at(candidates, k)
        assert why["choice"] == expected.name
        assert builder == auto.CONFIGS[expected.name].builder and budget == auto.CONFIGS[expected.name].split_budget
        assert why["predicted_frame_ms"][expected.name] == min(why["predicted_frame_ms"].values())
        seen.append(why["choice"])
    assert seen[0] == "lbvh" and seen[-1] == "sbvh" and "trbvh" in seen and "trbvh_split" in seen
    # The choice only moves towards slower builds as K grows.
    assert [names.index(n) for n in seen] == sorted(names.index(n) for n in seen)


def test_scaling_to_larger_meshes_favours_linear_builders():
    """SBVH's build grows as F log F and the others' as F, so on a mesh 100 times larger SBVH takes over later."""
    write_calibration()
    cal = calibration.calibration_for("cpu")
    small = {c.name: c for c in auto.predicted_candidates(cal, 100_000)}
    large = {c.name: c for c in auto.predicted_candidates(cal, 10_000_000)}
    assert large["lbvh"].build_s == pytest.approx(100 * small["lbvh"].build_s)
    assert large["sbvh"].build_s == pytest.approx(100 * small["sbvh"].build_s * math.log(1e7) / math.log(1e5))
    assert large["trbvh"].rays_per_s < small["trbvh"].rays_per_s
    switch_small = best_ranges(list(small.values()))[-1].k_from
    switch_large = best_ranges(list(large.values()))[-1].k_from
    assert switch_large > 100 * switch_small


def test_auto_build_records_its_choice_and_reason():
    write_calibration()
    mesh = small_mesh()
    for k, expected in ((1e4, "lbvh"), (1e12, "sbvh")):
        bvh = trbvh.build(mesh.vertices, mesh.faces, builder="auto", rays_per_frame=k)
        s = bvh.stats
        assert s["builder"] == expected and s["auto"]["choice"] == expected
        assert s["auto"]["rays_per_frame"] == k and s["auto"]["triangles"] == mesh.num_triangles
        assert "shortest predicted frame" in s["auto"]["reason"]
        assert str(calibration.cache_path("cpu")) in s["auto"]["reason"]
    bvh = trbvh.build(mesh.vertices, mesh.faces, builder="auto", rays_per_frame=1e9)
    assert bvh.stats["auto"]["choice"] == best_at(
        auto.predicted_candidates(calibration.calibration_for("cpu"), mesh.num_triangles), 1e9).name
    if bvh.stats["auto"]["choice"] == "trbvh_split":
        assert bvh.stats["split_references"] > mesh.num_triangles


def test_without_a_cache_auto_uses_the_built_in_defaults():
    assert calibration.load_calibration("cpu") is None
    cal = calibration.calibration_for("cpu")
    assert cal is calibration.BUILTIN_DEFAULTS["cpu"]
    assert set(cal["candidates"]) == set(calibration.CANDIDATES["cpu"])
    mesh = small_mesh()
    bvh = trbvh.build(mesh.vertices, mesh.faces, builder="auto", rays_per_frame=1e6)
    assert "built-in defaults" in bvh.stats["auto"]["reason"]
    assert bvh.stats["builder"] in trbvh.BUILDERS
    # The defaults are real measurements: LBVH builds fastest, and some configuration traces faster than it.
    c = cal["candidates"]
    assert min(c, key=lambda k: c[k]["build_s"]) == "lbvh"
    assert max(v["rays_per_s"] for v in c.values()) > c["lbvh"]["rays_per_s"]


def test_calibrate_measures_caches_and_is_used(cache_dir):
    data = trbvh.calibrate("cpu", triangles=2000, rays=2000)
    path = calibration.cache_path("cpu")
    assert data["path"] == str(path) and path.is_file() and path.parent == cache_dir
    assert path.name == f"calibration-cpu-{calibration.library_version()}.json"
    assert set(data["candidates"]) == set(calibration.CANDIDATES["cpu"])
    for c in data["candidates"].values():
        assert c["build_s"] > 0 and c["rays_per_s"] > 0 and c["sah"] > 0
    loaded = calibration.load_calibration("cpu")
    assert loaded["candidates"] == data["candidates"] and str(path) in loaded["source"]
    mesh = small_mesh()
    bvh = trbvh.build(mesh.vertices, mesh.faces, builder="auto", rays_per_frame=1e7)
    assert str(path) in bvh.stats["auto"]["source"]


@pytest.mark.parametrize("change", [
    {"version": "0.0.0-other"}, {"machine": "another machine, 64 cores"}, {"schema": -1}, {"device": "cuda"},
    {"candidates": {"lbvh": {"build_s": 0.01, "rays_per_s": 0.0}}}, {"candidates": {"bogus": HAND_MADE["lbvh"]}},
    {"triangles": "many"},
])
def test_stale_or_broken_caches_are_ignored(change):
    write_calibration(**change)
    assert calibration.load_calibration("cpu") is None
    assert calibration.calibration_for("cpu") is calibration.BUILTIN_DEFAULTS["cpu"]


def test_unreadable_cache_is_ignored():
    path = write_calibration()
    path.write_text("{ not json")
    assert calibration.load_calibration("cpu") is None


def test_cache_location_follows_the_environment(monkeypatch, tmp_path):
    monkeypatch.delenv("TRBVH_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert calibration.cache_dir() == tmp_path / "xdg" / "trbvh"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert calibration.cache_dir() == tmp_path / "home" / ".cache" / "trbvh"


@pytest.mark.parametrize("k, error, match", [
    (None, ValueError, "needs the number of rays"), (0, ValueError, "positive"), (-1e6, ValueError, "positive"),
    (float("nan"), ValueError, "finite"), (float("inf"), ValueError, "finite"), ("1e6", TypeError, "number"),
    (True, TypeError, "number"), ([1e6], TypeError, "number"),
])
def test_bad_rays_per_frame(k, error, match):
    mesh = small_mesh()
    with pytest.raises(error, match=f"rays_per_frame.*{match}"):
        trbvh.build(mesh.vertices, mesh.faces, builder="auto", rays_per_frame=k)


def test_numpy_rays_per_frame_is_accepted():
    mesh = small_mesh()
    bvh = trbvh.build(mesh.vertices, mesh.faces, builder="auto", rays_per_frame=np.int64(10**6))
    assert bvh.stats["auto"]["rays_per_frame"] == 1e6


def test_bad_auto_arguments():
    mesh = small_mesh()
    with pytest.raises(ValueError, match="rays_per_frame: only used with builder='auto'"):
        trbvh.build(mesh.vertices, mesh.faces, builder="trbvh", rays_per_frame=1e6)
    with pytest.raises(ValueError, match="split_budget"):
        trbvh.build(mesh.vertices, mesh.faces, builder="auto", rays_per_frame=1e6, split_budget=0.3)
    with pytest.raises(ValueError, match="device"):
        trbvh.build(mesh.vertices, mesh.faces, builder="auto", rays_per_frame=1e6, device="tpu")
    with pytest.raises(ValueError, match="device"):
        calibration.cache_path("tpu")
    with pytest.raises(ValueError, match="faces"):
        trbvh.build(mesh.vertices, mesh.faces[:, :2], builder="auto", rays_per_frame=1e6)
