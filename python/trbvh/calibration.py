"""Calibration of builder="auto": build times and ray rates of each candidate configuration on this machine,
measured once on a built-in scene and cached per device and library version.

The cache lives in $TRBVH_CACHE_DIR, else $XDG_CACHE_HOME/trbvh, else ~/.cache/trbvh, as
calibration-DEVICE-VERSION.json. Without a cached calibration, auto uses BUILTIN_DEFAULTS. builder="auto" never
measures by itself (a build call that sometimes takes seconds longer would surprise); `trbvh calibrate` or
trbvh.calibrate() measures once and caches.
"""

from __future__ import annotations

import datetime
import json
import os
from pathlib import Path

from . import _core
from .benchmark import (CONFIGS, Settings, add_rates, build_config, check_settings, machine, scene_rays,
                        trace_rates, tracers)
from .demo import demo_scene

SCHEMA = 1
CANDIDATES = {"cpu": ("lbvh", "trbvh", "trbvh_split", "sweep_sah", "sbvh"),
              "cuda": ("lbvh", "trbvh", "trbvh_split")}
CALIBRATION_TRIANGLES = 100_000
CALIBRATION_RAYS = 100_000

# CPU: measured with `trbvh calibrate` on the 2-core development machine (an Intel Xeon, 2 threads) at a quiet
# moment: the demo scene of 100,000 triangles, 100,000 diffuse rays from 2 viewpoints. On the GPU: the paper's
# DRAGON figures (Tables 3 and 4, GTX Titan, 871,414 triangles: LBVH 7 ms and 188.5 Mrays/s, ours 24 ms and 213.1,
# ours with 30% splits 30 ms and 220.9), until `trbvh calibrate --device cuda` caches this GPU's.
BUILTIN_DEFAULTS = {
    "cpu": {"source": "built-in defaults (2-core Intel Xeon, demo scene of 100,000 triangles)", "triangles": 100_000,
            "candidates": {"lbvh": {"build_s": 0.0216, "rays_per_s": 2.87e6},
                           "trbvh": {"build_s": 0.0325, "rays_per_s": 3.81e6},
                           "trbvh_split": {"build_s": 0.0817, "rays_per_s": 3.87e6},
                           "sweep_sah": {"build_s": 0.0716, "rays_per_s": 3.76e6},
                           "sbvh": {"build_s": 0.4024, "rays_per_s": 3.36e6}}},
    "cuda": {"source": "built-in defaults (paper Tables 3 and 4, GTX Titan, DRAGON)", "triangles": 871_414,
             "candidates": {"lbvh": {"build_s": 0.007, "rays_per_s": 188.5e6},
                            "trbvh": {"build_s": 0.024, "rays_per_s": 213.1e6},
                            "trbvh_split": {"build_s": 0.030, "rays_per_s": 220.9e6}}},
}


def library_version() -> str:
    return str(_core.build_info()["version"])


def cache_dir() -> Path:
    """$TRBVH_CACHE_DIR, else $XDG_CACHE_HOME/trbvh, else ~/.cache/trbvh."""
    if os.environ.get("TRBVH_CACHE_DIR"):
        return Path(os.environ["TRBVH_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "trbvh"


def _device(device) -> str:
    if device not in CANDIDATES:
        raise ValueError(f"device: expected one of {', '.join(map(repr, CANDIDATES))}, got {device!r}")
    return device


def cache_path(device: str = "cpu") -> Path:
    return cache_dir() / f"calibration-{_device(device)}-{library_version()}.json"


def _valid(data, device: str) -> bool:
    """A calibration of this device, library version and machine (a home folder shared between machines holds
    one file per device, so the machine's name is checked too), with usable numbers."""
    try:
        ok = (data["schema"] == SCHEMA and data["device"] == device and data["version"] == library_version()
              and data["machine"] == machine())
        cands = data["candidates"]
        return ok and int(data["triangles"]) > 1 and bool(cands) and all(
            key in CONFIGS and float(c["build_s"]) >= 0 and float(c["rays_per_s"]) > 0 for key, c in cands.items())
    except (KeyError, TypeError, ValueError, AttributeError):
        return False


def load_calibration(device: str = "cpu") -> dict | None:
    """The cached calibration of this device, library version and machine, or None when there is none, it is
    unreadable, or it was made by another version or on another machine."""
    path = cache_path(device)
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    if not _valid(data, device):
        return None
    data["source"] = f"calibration cached in {path} ({data.get('created', 'undated')}, {data.get('machine', '')})"
    return data


def calibration_for(device: str = "cpu") -> dict:
    """The cached calibration when there is one, else the built-in defaults; "source" says which."""
    return load_calibration(device) or BUILTIN_DEFAULTS[_device(device)]


def calibrate(device: str = "cpu", *, triangles: int = CALIBRATION_TRIANGLES, rays: int = CALIBRATION_RAYS,
              threads: int | None = None, save: bool = True, progress=None) -> dict:
    """Measures every candidate configuration of builder="auto" on ``device`` (build time: median of 3 builds
    after a warm-up; ray rate: diffuse rays from 2 viewpoints, runs taking turns, as `trbvh bench`) on the demo
    scene of ``triangles`` triangles, and caches the result (save=True) for later auto builds. On "cuda" the builds
    run and the rays are traced on the GPU. Returns the calibration.
    progress: a rich.progress.Progress to report to, or None."""
    device = _device(device)
    keys = CANDIDATES[device]
    settings = Settings(device=device, configs=keys, rays=rays, repeats=3, build_budget_s=10.0, views=2,
                        threads=threads, embree=False)
    check_settings(settings)
    task = progress.add_task("calibration", total=len(keys) + 1 + settings.repeats) if progress else None

    def step(text: str | None = None, advance: int = 1):
        if progress:
            progress.update(task, advance=advance, **({"description": text} if text else {}))

    step("calibration: demo scene and diffuse rays", 0)
    mesh = demo_scene(triangles)
    _, _, ray_sets = scene_rays(mesh, None, settings)
    step()
    rows, timed = {}, {}
    for key in keys:
        step(f"calibration: building with {CONFIGS[key].label}", 0)
        rows[key], bvh = build_config(mesh, CONFIGS[key], settings)
        timed.update(tracers(key, bvh, settings, single_thread=False))
        step()
    step("calibration: tracing", 0)
    rates = trace_rates(timed, ray_sets, settings.repeats, step)
    candidates = {}
    for key, row in rows.items():
        add_rates(row, rates, key)
        candidates[key] = {"builder": CONFIGS[key].builder, "split_budget": CONFIGS[key].split_budget,
                           "build_s": row["build_ms"] / 1e3, "rays_per_s": row["mrays"] * 1e6, "sah": row["sah"]}
    data = {"schema": SCHEMA, "device": device, "version": library_version(), "machine": machine(),
            "threads": threads or os.cpu_count(), "created": datetime.datetime.now().isoformat(timespec="seconds"),
            "scene": "demo", "triangles": mesh.num_triangles, "rays": sum(len(o) for o, _ in ray_sets),
            "trace_device": device, "candidates": candidates}
    if save:
        path = cache_path(device)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps(data, indent=1) + "\n")
        tmp.replace(path)
        data["path"] = str(path)
    return data
