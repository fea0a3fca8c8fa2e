"""`trbvh bench`: the measurements behind the paper's Tables 3 and 4 and Fig. 4 on the caller's scenes.

For each scene and builder configuration: build time (median wall time of trbvh.build(), everything from
receiving the triangles to being ready to cast rays, after a warm-up), SAH cost (Eq. 1), and the throughput of
diffuse inter-reflection rays averaged over several viewpoints (§6: cameras around a scanned object, inside the
box of an interior; primary rays -> hit points -> cosine-weighted bounce rays, trbvh.rays.camera_diffuse_rays),
the same rays for every builder. Embree (embreex) is measured on the same rays as a reference: its build is the
scene's commit (TriangleMesh creation and the first run()), its trace embreex's run(), which is single-threaded,
so our trace is measured with all threads and with one, and the per-thread comparison uses the latter. A scene's
BVHs are all built first and then traced in rounds that take turns (trace_rates), so that a slow spell of a
shared machine spreads over every builder instead of lowering one.

On device="cuda", lbvh and trbvh build on the GPU (wall time of trbvh.build() from host arrays, the upload
included) while SweepSAH and SBVH build on the CPU, as in the paper; every BVH is traced on the GPU (a CPU build
is uploaded at its first query, outside the timing), its rate from the kernel's own time (CUDA events), the rays
uploaded and the hits copied back outside it. There is no single-thread trace and no Embree row on the GPU.
"""

from __future__ import annotations

import datetime
import os
import platform
import statistics
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import _cuda
from .bvh import build
from .crossover import Candidate, best_ranges
from .demo import demo_scene
from .mesh import load_mesh
from .rays import SCENE_KINDS, camera_diffuse_rays, scene_kind, viewpoints

K_MIN, K_MAX = 1e4, 1e12
GPU_BUILDERS = ("lbvh", "trbvh")


@dataclass(frozen=True)
class Config:
    """A builder configuration: its key on the command line, its label in tables, builder and split budget."""

    key: str
    label: str
    builder: str
    split_budget: float = 0.0

    @property
    def splits(self) -> bool:
        return self.split_budget > 0 or self.builder == "sbvh"


CONFIGS = {c.key: c for c in (
    Config("lbvh", "LBVH", "lbvh"),
    Config("trbvh", "TRBVH", "trbvh"),
    Config("trbvh_split", "TRBVH (30% splits)", "trbvh", 0.3),
    Config("sweep_sah", "SweepSAH", "sweep_sah"),
    Config("sbvh", "SBVH", "sbvh"),
)}


@dataclass(frozen=True)
class Settings:
    """What `trbvh bench` measures and how often. rays: diffuse rays per scene, split over its viewpoints."""

    device: str = "cpu"
    configs: tuple[str, ...] = tuple(CONFIGS)
    rays: int = 500_000
    repeats: int = 3
    build_budget_s: float = 20.0
    views: int | None = None
    demo_triangles: int = 1_000_000
    threads: int | None = None
    embree: bool = True

    @staticmethod
    def quick(**overrides) -> "Settings":
        """Small and fast: for CI and a first look (20,000 rays, one timed run, a demo scene of 50,000 triangles,
        two viewpoints)."""
        base = dict(rays=20_000, repeats=1, build_budget_s=2.0, views=2, demo_triangles=50_000)
        base.update(overrides)
        return Settings(**base)


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores"


def gpu_name() -> str:
    """The first GPU's name as nvidia-smi reports it, or "unknown"."""
    import subprocess

    try:
        out = subprocess.run(["nvidia-smi", "--query-gpu=name", "--format=csv,noheader"], capture_output=True,
                             text=True, timeout=20)
    except (OSError, subprocess.TimeoutExpired):
        return "unknown"
    names = out.stdout.strip().splitlines()
    return names[0].strip() if out.returncode == 0 and names else "unknown"


def parse_scene(spec: str) -> tuple[str, str | None]:
    """'path' or 'path:interior' / 'path:object' (the viewpoint kind; auto-detected when absent)."""
    head, sep, tail = spec.rpartition(":")
    if sep and tail in SCENE_KINDS:
        return head, tail
    return spec, None


def scene_name(path: str) -> str:
    name = os.path.basename(path)
    for suffix in (".gz",):
        name = name[: -len(suffix)] if name.endswith(suffix) else name
    return os.path.splitext(name)[0]


def load_scene(path: str, settings: Settings):
    """(name, mesh) of a file, or of the built-in demo scene for "demo"."""
    if path == "demo":
        return "demo", demo_scene(settings.demo_triangles)
    return scene_name(path), load_mesh(path)


def timed_builds(fn, repeats: int, budget_s: float):
    """Wall times in ms of up to `repeats` calls of fn after a warm-up call, stopping early once `budget_s` is
    spent (at least one timed call; a warm-up longer than budget_s / 4 counts as a sample itself, its start-up
    costs being small beside it). Returns (times, last result)."""
    t0 = time.perf_counter()
    result = fn()
    warmup_s = time.perf_counter() - t0
    times = [warmup_s * 1e3] if warmup_s > budget_s / 4 else []
    spent = 0.0
    while not times or (len(times) < repeats and spent + warmup_s < budget_s):
        t0 = time.perf_counter()
        result = fn()
        elapsed = time.perf_counter() - t0
        times.append(elapsed * 1e3)
        spent += elapsed
    return times, result


def _timed(trace):
    """A tracer that returns its wall time in seconds."""
    def run(origins, directions) -> float:
        t0 = time.perf_counter()
        trace(origins, directions)
        return time.perf_counter() - t0
    return run


def _gpu_timed(bvh):
    """A tracer on the GPU that returns the kernel's time in seconds (CUDA events, without the upload of the rays
    and the copy of the hits)."""
    from . import _cuda_trace  # the kernel's time is not part of the public Hits

    return lambda origins, directions: _cuda_trace.intersect(bvh, origins, directions, 0.0, np.inf, False)[1] / 1e3


def trace_rates(tracers: dict, rays: list, repeats: int, progress=None) -> dict[str, list[float]]:
    """Rays per second of each tracer (name -> trace(origins, directions) returning seconds) on each viewpoint's
    rays: the median of `repeats` runs after a warm-up run on the first 1000 rays. The runs take turns (every
    tracer once per viewpoint, then again), so that a slow spell of a shared machine spreads over all of them
    rather than lowering one. progress: a callable told of each finished round, or None."""
    for trace in tracers.values():
        for origins, directions in rays:
            trace(origins[:1000], directions[:1000])
    times = {name: [[] for _ in rays] for name in tracers}
    for _ in range(repeats):
        for view, (origins, directions) in enumerate(rays):
            for name, trace in tracers.items():
                times[name][view].append(trace(origins, directions))
        if progress:
            progress()
    return {name: [len(o) / statistics.median(t) for (o, _), t in zip(rays, per_view)]
            for name, per_view in times.items()}


def scene_rays(mesh, kind: str | None, settings: Settings, seed: int = 1):
    """The viewpoints (their kind, their cameras) and each one's diffuse rays, traced with an LBVH."""
    tracer = build(mesh.vertices, mesh.faces, builder="lbvh", threads=settings.threads)
    if kind is None:
        kind = scene_kind(mesh, bvh=tracer)
    cameras = viewpoints(mesh, settings.views, kind=kind, bvh=tracer)
    per_view = max(1, settings.rays // len(cameras))
    rays = [camera_diffuse_rays(tracer, mesh, cam, per_view, seed=seed + k) for k, cam in enumerate(cameras)]
    return kind, cameras, rays


_ONE_RAY = (np.zeros((1, 3), np.float32), np.ones((1, 3), np.float32))


def _build_config(mesh, config: Config, device: str, threads, trace_device: str):
    """A build that ends ready to cast rays, as Table 3's build times do: the trace copy that a build leaves to
    the first query is made, by one query where rays are traced on the CPU, and directly for a GPU build."""
    def run():
        bvh = build(mesh.vertices, mesh.faces, builder=config.builder, device=device,
                    split_budget=config.split_budget, threads=threads)
        if trace_device == "cpu":
            bvh.intersect(*_ONE_RAY, threads=threads)
        elif device == "cuda":
            from . import _cuda_trace

            _cuda_trace.trace_of(bvh)
        return bvh
    return run


def build_config(mesh, config: Config, settings: Settings) -> tuple[dict, object]:
    """Build times (timed_builds), SAH and references of one configuration on one scene: (row, the BVH)."""
    device = settings.device if config.builder in GPU_BUILDERS else "cpu"
    build_fn = _build_config(mesh, config, device, settings.threads, settings.device)
    times, bvh = timed_builds(build_fn, settings.repeats, settings.build_budget_s)
    stats = bvh.stats
    row = {"config": config.key, "label": config.label, "builder": config.builder,
           "split_budget": config.split_budget, "build_device": device, "build_ms": statistics.median(times),
           "build_ms_runs": times, "sah": bvh.sah_cost(), "references": stats["references"],
           "split_references": stats["split_references"], "triangles": stats["triangles"],
           "trace_device": settings.device}
    return row, bvh


def tracers(key: str, bvh, settings: Settings, single_thread: bool) -> dict:
    """The timed ray queries of one BVH: (key, "all") with all threads, or on the GPU when settings.device is
    "cuda", and (key, "one") with one thread on the CPU when single_thread."""
    if settings.device == "cuda":
        return {(key, "all"): _gpu_timed(bvh)}
    out = {(key, "all"): _timed(lambda o, d: bvh.intersect(o, d, threads=settings.threads))}
    if single_thread:
        out[key, "one"] = _timed(lambda o, d: bvh.intersect(o, d, threads=1))
    return out


def add_rates(row: dict, rates: dict, key: str) -> dict:
    """Copies the rates of trace_rates() for `key` into its row as Mrays/s, per viewpoint and their mean."""
    for which, field in (("all", "mrays"), ("one", "mrays_1_thread")):
        if (key, which) in rates:
            per_view = [r / 1e6 for r in rates[key, which]]
            row[f"{field}_per_view"] = per_view
            row[field] = float(np.mean(per_view))
    return row


def measure_config(mesh, config: Config, rays: list, settings: Settings, *, single_thread: bool = True) -> dict:
    """Build times, SAH, references and ray rates (all threads, and one thread when single_thread; on the GPU
    when settings.device is "cuda") of one configuration on one scene."""
    row, bvh = build_config(mesh, config, settings)
    rates = trace_rates(tracers(config.key, bvh, settings, single_thread), rays, settings.repeats)
    return add_rates(row, rates, config.key)


def embree_available() -> bool:
    try:
        import embreex  # noqa: F401
    except ImportError:
        return False
    return True


def embreex_version() -> str:
    try:
        from importlib.metadata import version

        return version("embreex")
    except Exception:  # installed without distribution metadata
        return "unknown"


def build_embree(mesh, rays: list, settings: Settings) -> tuple[dict, object]:
    """Embree through embreex: build = TriangleMesh creation + the first run() (Embree commits the scene
    lazily on the first query; that run traces one ray). Returns (row, the committed scene), whose
    run(..., output=1) returns distances, triangles and barycentrics as our intersect() does."""
    from embreex import mesh_construction, rtcore_scene

    one_o, one_d = rays[0][0][:1], rays[0][1][:1]

    def commit():
        scene = rtcore_scene.EmbreeScene()
        mesh_construction.TriangleMesh(scene, mesh.vertices, mesh.faces)
        scene.run(one_o, one_d)
        return scene

    times, scene = timed_builds(commit, settings.repeats, settings.build_budget_s)
    return ({"config": "embree", "label": "Embree (reference)", "builder": f"embreex {embreex_version()}",
             "build_device": "cpu", "build_ms": statistics.median(times), "build_ms_runs": times,
             "note": "embreex run() traces on one thread; its commit uses Embree's own threads"}, scene)


def scene_crossover(rows: list[dict]) -> dict:
    """Fig. 4's crossover for one scene over our configurations (all threads): the best ranges of K."""
    candidates = [Candidate(r["config"], r["build_ms"] / 1e3, r["mrays"] * 1e6) for r in rows if "mrays" in r]
    ranges = best_ranges(candidates, K_MIN, K_MAX)
    return {"ranges": [{"config": r.name, "k_from": r.k_from, "k_to": r.k_to} for r in ranges]}


def check_settings(settings: Settings) -> None:
    if settings.device not in ("cpu", "cuda"):
        raise ValueError(f"device: expected 'cpu' or 'cuda', got {settings.device!r}")
    if settings.device == "cuda":
        _cuda.require()
    unknown = [c for c in settings.configs if c not in CONFIGS]
    if unknown or not settings.configs:
        raise ValueError(f"builders: unknown {', '.join(map(repr, unknown)) or 'none given'} "
                         f"(available: {', '.join(CONFIGS)})")
    if settings.rays < 1000:
        raise ValueError(f"rays: need at least 1000, got {settings.rays}")
    if settings.repeats < 1:
        raise ValueError(f"repeats: must be >= 1, got {settings.repeats}")
    if settings.views is not None and settings.views < 1:
        raise ValueError(f"views: must be >= 1, got {settings.views}")
    if settings.demo_triangles < 100:
        raise ValueError(f"demo_triangles: must be >= 100, got {settings.demo_triangles}")
    if not settings.build_budget_s > 0:
        raise ValueError(f"build_budget_s: must be > 0, got {settings.build_budget_s}")


def run(scenes: list[str], settings: Settings, progress=None) -> dict:
    """Measures every scene ("demo" or a mesh file, optionally ':interior' / ':object') and returns every
    number as a JSON-ready dict. progress: a rich.progress.Progress to report to, or None."""
    check_settings(settings)
    if not scenes:
        raise ValueError("scenes: give at least one mesh file or 'demo'")
    specs = [parse_scene(s) for s in scenes]
    for path, _ in specs:
        if path != "demo" and not os.path.isfile(path):
            raise FileNotFoundError(f"bench: no such file: {path}")
    embree = settings.embree and settings.device == "cpu" and embree_available()
    builds = len(settings.configs) + int(embree)
    steps_per_scene = 1 + builds + settings.repeats
    task = progress.add_task("bench", total=len(specs) * steps_per_scene) if progress else None

    def step(text: str | None = None, advance: int = 1):
        if progress:
            progress.update(task, advance=advance, **({"description": text} if text else {}))

    results = {"machine": machine(), "date": datetime.date.today().isoformat(), "device": settings.device,
               "threads": settings.threads or os.cpu_count(),
               "settings": settings.__dict__ | {"configs": list(settings.configs)},
               "embree": embree, "scenes": []}
    if settings.device == "cuda":
        from .info import build_info

        results["gpu"] = build_info() | {"name": gpu_name()}
    for path, kind in specs:
        step(f"loading {path}", 0)
        name, mesh = load_scene(path, settings)
        step(f"{name}: viewpoints and diffuse rays", 0)
        kind, cameras, rays = scene_rays(mesh, kind, settings)
        step()
        scene = {"name": name, "path": path, "triangles": mesh.num_triangles, "kind": kind,
                 "viewpoints": [{"eye": c.eye, "target": c.target} for c in cameras],
                 "rays_per_view": [len(r[0]) for r in rays], "rows": []}
        timed = {}
        for key in settings.configs:
            step(f"{name}: building with {CONFIGS[key].label}", 0)
            row, bvh = build_config(mesh, CONFIGS[key], settings)
            scene["rows"].append(row)
            timed.update(tracers(key, bvh, settings, single_thread=True))
            step()
        if embree:
            step(f"{name}: building with Embree", 0)
            scene["embree"], embree_scene = build_embree(mesh, rays, settings)
            timed["embree", "one"] = _timed(lambda o, d, sc=embree_scene: sc.run(o, d, output=1))
            step()
        step(f"{name}: tracing {sum(len(o) for o, _ in rays):,} rays with each BVH, {settings.repeats} rounds", 0)
        rates = trace_rates(timed, rays, settings.repeats, step)
        for row in scene["rows"]:
            add_rates(row, rates, row["config"])
        if embree:
            add_rates(scene["embree"], rates, "embree")
        scene["crossover"] = scene_crossover(scene["rows"])
        results["scenes"].append(scene)
        del timed, rates
    return results


def write_outputs(results: dict, out_dir, name: str | None = None) -> dict:
    """Writes NAME.json (every number), NAME.md (Tables 3/4 and the crossover ranges) and crossover_DEVICE.png
    (Fig. 4) into out_dir; NAME defaults to "crossover" on the CPU and "crossover_cuda" on the GPU. Returns the
    paths by kind."""
    import json

    from .benchmark_report import markdown
    from .crossover_plot import plot_crossover

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    name = name or ("crossover" if results["device"] == "cpu" else f"crossover_{results['device']}")
    paths = {"json": out / f"{name}.json", "md": out / f"{name}.md", "png": out / f"crossover_{results['device']}.png"}
    paths["json"].write_text(json.dumps(results, indent=1, default=float) + "\n")
    paths["md"].write_text(markdown(results, png_name=paths["png"].name))
    plot_crossover(results, paths["png"])
    return paths
