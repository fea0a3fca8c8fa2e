"""GPU ray tracing throughput per builder, in the shape of the paper's Tables 3 and 4 (Perf, SAH, Build per scene,
and the average relative to SweepSAH / SBVH), on every shared scene.

Rays: --rays diffuse bounce rays per scene (trbvh.rays.diffuse_rays), closest hit, unbounded, already in device
memory. "Perf" traces them in a screen-like order (sorted by the Morton code of their origins: a renderer's bounce
rays come per pixel, so neighbours start close together while their directions are random), "random order" as
generated (origins uniform by area, so consecutive rays share nothing). Each figure is the median GPU time (CUDA
events around the kernel) of --repeats launches after --warmup. Every BVH is traced by the same kernel, each built
on the CPU and uploaded (LBVH's and TRBVH's, with and without §5 pre-splitting, equal their GPU builds array for
array, which is checked here by SAH). Build: LBVH's and TRBVH's end-to-end GPU time (CUDA events, median of 5 after
a warm-up, inputs on the GPU, the trace copy that their first query makes included), SweepSAH's and SBVH's wall time
on all CPU cores. Steps: mean nodes and leaves visited per ray.

Usage: python bench/bench_gpu_trace.py [--rays 4194304] [--repeats 10] [--warmup 3] [--scenes bunny sponza ...]
Runs in about a minute on an H100 with 16 CPU cores (most of it SBVH builds and ray generation on the CPU).
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import trbvh
from trbvh import _cuda_trace
from common import available_scenes, load, table, write_report

TABLE3 = [("SweepSAH", dict(builder="sweep_sah"), "cpu"), ("TRBVH", dict(builder="trbvh"), "cuda"),
          ("LBVH", dict(builder="lbvh"), "cuda")]
TABLE4 = [("SBVH", dict(builder="sbvh"), "cpu"), ("TRBVH (no splits)", dict(builder="trbvh"), "cuda"),
          ("TRBVH (10% splits)", dict(builder="trbvh", split_budget=0.1), "cuda"),
          ("TRBVH (30% splits)", dict(builder="trbvh", split_budget=0.3), "cuda"),
          ("TRBVH (50% splits)", dict(builder="trbvh", split_budget=0.5), "cuda")]


def morton_order(points: np.ndarray) -> np.ndarray:
    """The order of points along a 30-bit Morton curve over their bounding box."""
    lo, hi = points.min(axis=0), points.max(axis=0)
    q = ((points - lo) / np.maximum(hi - lo, 1e-30) * 1023).astype(np.uint64)
    code = np.zeros(len(points), np.uint64)
    for bit in range(10):
        for axis in range(3):
            code |= ((q[:, axis] >> np.uint64(bit)) & np.uint64(1)) << np.uint64(3 * bit + axis)
    return np.argsort(code, kind="stable")


def trace_ms(bvh, o, d, repeats: int, warmup: int) -> float:
    for _ in range(warmup):
        _cuda_trace.intersect(bvh, o, d, 0.0, np.inf, False)
    return statistics.median(_cuda_trace.intersect(bvh, o, d, 0.0, np.inf, False)[1] for _ in range(repeats))


def build(mesh, dv, df, config: dict, device: str):
    """The BVH and its build time in ms (GPU: CUDA events, median of 5 after a warm-up, the trace copy that the
    first query makes included; CPU: one wall time)."""
    if device == "cuda":
        trbvh.build(dv, df, device="cuda", **config)
        runs = [trbvh.build(dv, df, device="cuda", **config) for _ in range(5)]
        for b in runs:
            _cuda_trace.trace_of(b)
        return runs[-1], statistics.median(sum(b.stats["times_ms"].values()) + b.stats["trace_copy_ms"] for b in runs)
    t0 = time.perf_counter()
    bvh = trbvh.build(mesh.vertices, mesh.faces, **config)
    return bvh, (time.perf_counter() - t0) * 1e3


def fmt_build(ms: float, device: str) -> str:
    text = f"{ms / 1e3:.1f} s" if ms >= 1e4 else f"{ms:.0f} ms" if ms >= 10 else f"{ms:.2f} ms"
    return text + ("" if device == "cuda" else " (CPU)" if device == "cpu" else f" ({device})")


def card_name() -> str:
    import cupy

    name = cupy.cuda.runtime.getDeviceProperties(cupy.cuda.Device().id)["name"]
    return name.decode() if isinstance(name, bytes) else str(name)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--rays", type=int, default=1 << 22)
    parser.add_argument("--repeats", type=int, default=10)
    parser.add_argument("--warmup", type=int, default=3)
    parser.add_argument("--scenes", nargs="*", default=None)
    parser.add_argument("--check", type=int, default=100_000, help="rays checked against the CPU traversal")
    args = parser.parse_args()
    if not trbvh.cuda_available():
        raise SystemExit("bench_gpu_trace: no CUDA device (trbvh.cuda_available() is False)")
    import cupy

    scenes = args.scenes or available_scenes()
    results: dict = {}  # (label, scene) -> dict
    built: dict = {}  # (scene, config, device) -> dict, shared by the rows of both tables
    # First every BVH built on the CPU and uploaded (LBVH's and TRBVH's equal their GPU builds array for array, so
    # they trace alike); then the GPU build times of LBVH and TRBVH, so that a failing GPU build leaves the rest.
    for scene in scenes:
        mesh = load(scene)
        o, d = trbvh.rays.diffuse_rays(mesh, args.rays, seed=1)
        order = morton_order(o)
        rays = {"sorted": (cupy.asarray(o[order]), cupy.asarray(d[order])), "random": (cupy.asarray(o), cupy.asarray(d))}
        for label, config, device in TABLE3 + TABLE4:
            key = (scene, tuple(sorted(config.items())), device)
            if key not in built:
                bvh, build_ms = build(mesh, None, None, config, "cpu")
                perf = {k: args.rays / trace_ms(bvh, *r, args.repeats, args.warmup) / 1e3 for k, r in rays.items()}
                steps = _cuda_trace.intersect(bvh, *rays["sorted"], 0.0, np.inf, True)[0].steps
                hits = _cuda_trace.intersect(bvh, *rays["sorted"], 0.0, np.inf, False)[0]
                # The GPU's answers against the CPU traversal's on the first rays of the random order.
                k = min(args.check, args.rays)
                cpu = bvh.intersect(o[:k], d[:k], device="cpu")
                gpu = _cuda_trace.intersect(bvh, *(a[:k] for a in rays["random"]), 0.0, np.inf, False)[0]
                hit = cpu.prim >= 0
                t_err = np.abs(gpu.t.get()[hit] - cpu.t[hit]) / np.maximum(np.abs(cpu.t[hit]), 1e-30)
                disagree = int((gpu.prim.get() != cpu.prim).sum() + (t_err > 1e-6).sum())
                built[key] = dict(perf=perf["sorted"], random=perf["random"], sah=bvh.sah_cost(), build=build_ms,
                                  device="cpu", steps=float(steps.mean()), hit=float((hits.prim >= 0).mean()),
                                  refs=bvh.stats["references"], tris=bvh.stats["triangles"], config=config,
                                  gpu=device == "cuda", checked=k, disagree=disagree)
                print(scene, label, {m: round(v, 1) for m, v in perf.items()}, f"disagree {disagree}/{k}", flush=True)
                del bvh
            results[label, scene] = built[key]
        del rays
        cupy.get_default_memory_pool().free_all_blocks()
        trbvh._core.cuda_release_memory()
    report(args, scenes, results)
    for scene in scenes:
        mesh = load(scene)
        dv, df = cupy.asarray(mesh.vertices), cupy.asarray(mesh.faces)
        for (s, _, _), r in built.items():
            if s != scene or not r["gpu"]:
                continue
            bvh, r["build"] = build(mesh, dv, df, r["config"], "cuda")
            r["device"] = "cuda"
            if bvh.sah_cost() != r["sah"]:
                r["device"] = "cuda, SAH differs from the CPU build's"
            print(scene, r["config"], f"GPU build {r['build']:.3f} ms", flush=True)
        del dv, df
    report(args, scenes, results)


def report(args, scenes, results) -> None:
    detail_rows = []
    for (label, scene), r in results.items():
        detail_rows.append([scene, label, f"{r['perf']:.0f}", f"{r['random']:.0f}", f"{r['steps']:.1f}",
                            f"{100 * r['hit']:.1f}%", f"{r['refs'] / r['tris'] - 1:.1%}", f"{r['sah']:.2f}",
                            fmt_build(r["build"], r["device"]), f"{r['disagree']}/{r['checked']:,}"])

    def paper_table(rows, base: str) -> str:
        header = ["Builder"] + [f"{s} {c}" for s in scenes for c in ("Perf Mrays/s", "SAH", "Build")] + \
                 [f"avg Perf % of {base}", f"avg SAH % of {base}", f"avg Build % of {base}"]
        out = []
        for label, _, _ in rows:
            cells = [label]
            for s in scenes:
                r = results[label, s]
                cells += [f"{r['perf']:.0f}", f"{r['sah']:.2f}", fmt_build(r["build"], r["device"])]
            for k in ("perf", "sah", "build"):
                cells.append(f"{100 * statistics.mean(results[label, s][k] / results[base, s][k] for s in scenes):.1f}")
            out.append(cells)
        return table(header, out)

    ratio = statistics.mean(results["TRBVH", s]["perf"] / results["SweepSAH", s]["perf"] for s in scenes)
    target = [s for s in ("sibenik", "sponza") if s in scenes]
    body = (f"GPU: **{card_name()}**. {args.rays:,} diffuse rays per scene (seed 1), closest hit; median of "
            f"{args.repeats} kernel launches (CUDA events) after {args.warmup}. Perf: rays in Morton order of their "
            f"origins (screen-like); random order in the detail table, with the rays (of the first {args.check:,} "
            f"in random order) whose triangle or t (beyond 1e-6 relative) differs from the CPU traversal's. Build: "
            f"GPU end to end (CUDA events) unless marked CPU (wall time, all cores).\n\n"
            f"Without splitting (Table 3):\n\n{paper_table(TABLE3, 'SweepSAH')}\n\n"
            f"With splitting (Table 4):\n\n{paper_table(TABLE4, 'SBVH')}\n\n"
            f"Detail:\n\n"
            + table(["scene", "builder", "Mrays/s (Morton order)", "Mrays/s (random order)", "steps/ray", "rays hit",
                     "splits", "SAH", "build", "differ from CPU"], detail_rows)
            + f"\n\nTargets (H100): TRBVH ≥ 1500 Mrays/s on sibenik and sponza: "
            + ", ".join(f"{s} {results['TRBVH', s]['perf']:.0f}" for s in target)
            + f"; TRBVH ≥ 97% of SweepSAH's throughput averaged over the scenes: {100 * ratio:.1f}%.")
    write_report("gpu_trace", "GPU ray tracing: diffuse rays per builder (paper Tables 3 and 4)", body)


if __name__ == "__main__":
    main()
