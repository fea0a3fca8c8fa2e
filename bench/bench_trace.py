"""Ray tracing throughput on diffuse bounce rays (trbvh.rays.diffuse_rays, the workload of the paper's §6) for the
shared scenes: closest-hit Mrays/s with 1 and 2 threads for each builder's BVH, beside Embree's (embreex) on the same
rays in the same run. embreex's run() traces on one thread, so the ratio compares one thread with one thread.

Every figure is the median wall time of --repeats runs after a warm-up run; our 1-thread, 2-thread and Embree's
runs take turns. Both sides return t, the triangle and
the barycentrics of every ray (Embree through run(..., output=1)). The disagreement column counts rays where one
side hits and the other misses or the distances differ by more than 1e-4 relative.
Usage: python bench/bench_trace.py [--repeats 5] [--rays 500000] [--builders trbvh,lbvh,sweep_sah] [--scenes ...]
"""

from __future__ import annotations

import argparse
import statistics

import numpy as np

import trbvh
from common import available_scenes, load, median_time, table, write_report


def embree_scene(mesh):
    from embreex import mesh_construction, rtcore_scene

    scene = rtcore_scene.EmbreeScene()
    mesh_construction.TriangleMesh(scene, mesh.vertices, mesh.faces)
    return scene


def mrays(n: int, ms: float) -> float:
    return n / ms / 1e3


def disagreement(t: np.ndarray, t_ref: np.ndarray) -> float:
    hit, hit_ref = np.isfinite(t), np.isfinite(t_ref)
    both = hit & hit_ref
    far = np.abs(t[both] - t_ref[both]) > 1e-4 * t_ref[both]
    return (int((hit != hit_ref).sum()) + int(far.sum())) / len(t)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--rays", type=int, default=500_000)
    parser.add_argument("--builders", default=",".join(b for b in ("trbvh", "lbvh", "sweep_sah") if b in trbvh.BUILDERS))
    parser.add_argument("--scenes", default="bunny,sponza,sibenik,dragon")
    args = parser.parse_args()

    rows = []
    ratios: dict[str, list[float]] = {}
    for name in [s for s in args.scenes.split(",") if s in available_scenes()]:
        mesh = load(name)
        origins, directions = trbvh.rays.diffuse_rays(mesh, args.rays, seed=1)
        scene = embree_scene(mesh)
        out = scene.run(origins, directions, output=1)
        t_ref = np.where(out["primID"] >= 0, out["tfar"], np.float32(np.inf))
        for builder in args.builders.split(","):
            bvh = trbvh.build(mesh.vertices, mesh.faces, builder=builder)
            hits = bvh.intersect(origins, directions)
            # The three measurements take turns, so that a change of load on the machine hits all of them.
            runs = {"one": lambda: bvh.intersect(origins, directions, threads=1),
                    "two": lambda: bvh.intersect(origins, directions, threads=2),
                    "embree": lambda: scene.run(origins, directions, output=1)}
            ms = {key: [] for key in runs}
            for _ in range(args.repeats):
                for key, run in runs.items():
                    ms[key].append(median_time(run, repeats=1, warmup=0)[0])
            one, two, embree = (mrays(args.rays, statistics.median(ms[k])) for k in ("one", "two", "embree"))
            ratios.setdefault(builder, []).append(one / embree)
            rows.append([name, builder, f"{bvh.sah_cost():.1f}", f"{one:.2f}", f"{two:.2f}", f"{embree:.2f}",
                         f"{one / embree:.2f}×", f"{np.isfinite(hits.t).mean():.1%}",
                         f"{disagreement(hits.t, t_ref):.1e}"])
            print(" | ".join(rows[-1]), flush=True)

    body = table(["scene", "builder", "SAH", "Mrays/s 1 thread", "Mrays/s 2 threads", "Embree Mrays/s (1 thread)",
                  "ratio per thread", "rays hit", "disagree"], rows)
    geo = [f"{b}: {float(np.exp(np.mean(np.log(r)))):.2f}×" for b, r in ratios.items()]
    body += (f"\n\n{args.rays:,} diffuse rays per scene (seed 1), median of {args.repeats} runs after a warm-up. "
             f"Geometric mean of the per-thread ratio to Embree: {', '.join(geo)}. "
             f"Embree: embreex {embreex_version()}, its default scene (BVH of its own build, SIMD traversal).")
    write_report("trace", "Ray tracing throughput, diffuse rays, against Embree", body)


def embreex_version() -> str:
    try:
        from importlib.metadata import version

        return version("embreex")
    except Exception:  # not installed as a distribution
        return "unknown"


if __name__ == "__main__":
    main()
