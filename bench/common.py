"""Shared pieces of the benchmarks: scenes, medians after a warm-up, the machine's name, Markdown tables."""

from __future__ import annotations

import datetime
import os
import statistics
import time
from pathlib import Path

import trbvh
from trbvh.benchmark import machine

ROOT = Path(__file__).resolve().parents[1]
SCENES_DIR = Path(os.environ.get("TRBVH_SCENES", ROOT.parent / "shared" / "scenes"))
SCENE_FILES = {"bunny": "bunny.obj", "sponza": "sponza.obj", "sibenik": "sibenik.obj", "dragon": "dragon.ply.gz"}
# SAH of Embree 3.13's binned builder, from ../shared/scenes/README.md.
EMBREE_BINNED_SAH = {"bunny": 36.9, "sponza": 77.6, "sibenik": 54.5, "dragon": 57.4}
OUT_DIR = ROOT / "bench" / "out"


def load(name: str) -> trbvh.Mesh:
    """A shared scene by name, or "demo" for the built-in scene of 1M triangles."""
    if name == "demo":
        return trbvh.demo_scene(1_000_000)
    return trbvh.load_mesh(SCENES_DIR / SCENE_FILES[name])


def available_scenes() -> list[str]:
    return [n for n, f in SCENE_FILES.items() if (SCENES_DIR / f).is_file()]


def median_time(fn, repeats: int = 5, warmup: int = 1):
    """Median wall time in ms of `repeats` calls after `warmup` calls, and the last result."""
    result = None
    for _ in range(warmup):
        result = fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = fn()
        times.append((time.perf_counter() - t0) * 1e3)
    return statistics.median(times), result


def median_stages(build, repeats: int = 5, warmup: int = 1) -> tuple[dict, trbvh.Bvh]:
    """Per-stage medians (ms) of bvh.stats["times_ms"] over `repeats` builds after `warmup`."""
    for _ in range(warmup):
        build()
    runs, bvh = [], None
    for _ in range(repeats):
        bvh = build()
        runs.append(bvh.stats["times_ms"])
    stages = {k: statistics.median(r[k] for r in runs) for k in runs[0]}
    stages["total"] = statistics.median(sum(r.values()) for r in runs)
    return stages, bvh


def table(header: list[str], rows: list[list]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def write_report(name: str, title: str, body: str) -> Path:
    """Writes bench/out/NAME.md with a heading naming the machine and the date, and prints it."""
    OUT_DIR.mkdir(parents=True, exist_ok=True)
    text = f"## {title}\n\nMachine: {machine()}. Date: {datetime.date.today().isoformat()}.\n\n{body}\n"
    path = OUT_DIR / f"{name}.md"
    path.write_text(text)
    print(text)
    return path
