"""builder="auto": the configuration the crossover model (Fig. 4) says gives the shortest frame, build + K / rate,
for K rays per frame on a mesh of F triangles, from the calibration of this device (trbvh.calibration).

The calibration measured each candidate on a scene of F0 triangles. For F triangles the model scales its build
time by F / F0 (LBVH and TRBVH are linear: radix sort, a bounded number of treelet rounds), times
log F / log F0 for the top-down builders SweepSAH and SBVH (sorting and partitioning at every level), and its
ray rate by log F0 / log F (traversal depth grows with log F). The last factor is common to every candidate, so
it moves the crossovers but never changes which candidate traces fastest.
"""

from __future__ import annotations

import math

import numpy as np

from .benchmark import CONFIGS
from .calibration import CANDIDATES as CANDIDATE_CONFIGS, calibration_for
from .crossover import Candidate, best_at, format_k

TOP_DOWN = ("sweep_sah", "sbvh")
CANDIDATE_DEVICES = tuple(CANDIDATE_CONFIGS)


def rays_per_frame_value(value) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"rays_per_frame: expected a number, got {type(value).__name__}")
    value = float(value)
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"rays_per_frame: must be positive and finite, got {value}")
    return value


def predicted_candidates(calibration: dict, triangles: int) -> list[Candidate]:
    """The calibration's candidates scaled from its scene to a mesh of `triangles` (see the module's text)."""
    f0 = float(calibration["triangles"])
    f = float(max(triangles, 2))
    depth = math.log2(f) / math.log2(max(f0, 2.0))
    out = []
    for key, c in calibration["candidates"].items():
        build_s = float(c["build_s"]) * f / f0 * (depth if key in TOP_DOWN else 1.0)
        out.append(Candidate(key, build_s, float(c["rays_per_s"]) / depth))
    return out


def choose(triangles: int, rays_per_frame, device: str = "cpu") -> tuple[str, float, dict]:
    """(builder, split_budget, why) for a mesh of `triangles` and K = rays_per_frame on `device`; `why` holds K,
    the choice, a sentence giving the reason, the predicted frame times of every candidate and the source of the
    numbers."""
    k = rays_per_frame_value(rays_per_frame)
    calibration = calibration_for(device)
    candidates = predicted_candidates(calibration, triangles)
    best = best_at(candidates, k)
    config = CONFIGS[best.name]
    runner_up = min((c for c in candidates if c is not best), key=lambda c: c.frame_s(k), default=None)
    reason = (f"{config.label}: the shortest predicted frame for {format_k(k)} rays on {triangles:,} triangles, "
              f"{best.frame_s(k) * 1e3:.3g} ms (build {best.build_s * 1e3:.3g} ms + rays at "
              f"{best.rays_per_s / 1e6:.3g} Mrays/s)")
    if runner_up is not None:
        reason += f", against {CONFIGS[runner_up.name].label}'s {runner_up.frame_s(k) * 1e3:.3g} ms"
    reason += f"; from the {calibration['source']}"
    why = {"rays_per_frame": k, "choice": best.name, "label": config.label, "split_budget": config.split_budget,
           "reason": reason,
           "triangles": int(triangles), "device": device,
           "predicted_frame_ms": {c.name: c.frame_s(k) * 1e3 for c in candidates},
           "predicted_build_ms": {c.name: c.build_s * 1e3 for c in candidates},
           "predicted_mrays": {c.name: c.rays_per_s / 1e6 for c in candidates},
           "source": calibration["source"]}
    return config.builder, config.split_budget, why


def build_auto(vertices, faces, rays_per_frame, *, device: str, split_budget: float, **options):
    """trbvh.build(builder="auto"): chooses, builds, and records the choice in stats["auto"]."""
    from .bvh import build

    if rays_per_frame is None:
        raise ValueError("rays_per_frame: builder='auto' needs the number of rays per frame (K of the crossover "
                         "model) to choose a builder")
    if split_budget != 0.0:
        raise ValueError("split_budget: builder='auto' chooses the split budget itself; leave it at 0")
    if device not in CANDIDATE_DEVICES:
        raise ValueError(f"device: unknown device {device!r} (available: {', '.join(map(repr, CANDIDATE_DEVICES))})")
    shape = getattr(faces, "shape", None)
    triangles = int(shape[0]) if shape is not None and len(shape) >= 1 else len(np.asarray(faces))
    builder, budget, why = choose(triangles, rays_per_frame, device)
    bvh = build(vertices, faces, builder=builder, device=device, split_budget=budget, **options)
    bvh._auto = why
    return bvh
