"""Triangle pre-splitting (paper §5) in the shape of Table 4: split budgets β = 0, 0.1, 0.3, 0.5 on sponza, sibenik,
dragon and the demo scene; references, SAH cost, ray throughput on diffuse rays and build time.

The builder is trbvh when it exists (the paper's Table 4 measures its own builder), else lbvh. Build time is the
median wall time of build() (everything from receiving the triangles to being ready to cast rays) over --repeats
builds after a warm-up; ray throughput is the median of --repeats closest-hit runs of --rays diffuse bounce rays
(trbvh.rays.diffuse_rays, §6's workload), the same rays for every β of a scene. Ratios are to β = 0 in the same run.
Ray columns appear once Bvh.intersect exists.
Usage: python bench/bench_presplit.py [--repeats 3] [--rays 500000] [--threads N] [--demo-triangles 1000000]
"""

from __future__ import annotations

import argparse
import statistics
import time

import trbvh
from common import available_scenes, load, median_time, table, write_report

BUDGETS = (0.0, 0.1, 0.3, 0.5)
SCENES = ("sponza", "sibenik", "dragon", "demo")


def ray_throughput(bvh: trbvh.Bvh, origins, directions, repeats: int, threads) -> float:
    """Median Mrays/s of closest-hit queries, after a warm-up query."""
    bvh.intersect(origins[:1000], directions[:1000], threads=threads)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        bvh.intersect(origins, directions, threads=threads)
        times.append(time.perf_counter() - t0)
    return len(origins) / statistics.median(times) / 1e6


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--rays", type=int, default=500_000)
    parser.add_argument("--threads", type=int, default=None, help="CPU threads for builds and rays (default: all)")
    parser.add_argument("--demo-triangles", type=int, default=1_000_000)
    parser.add_argument("--scenes", default=",".join(SCENES))
    args = parser.parse_args()

    builder = "trbvh" if "trbvh" in trbvh.BUILDERS else "lbvh"
    trace = hasattr(trbvh.Bvh, "intersect") and hasattr(trbvh, "rays")
    wanted = args.scenes.split(",")
    scenes = [s for s in wanted if s == "demo" or s in available_scenes()]

    rows, summary = [], {}
    for name in scenes:
        mesh = trbvh.demo_scene(args.demo_triangles) if name == "demo" else load(name)
        m = mesh.num_triangles
        rays = trbvh.rays.diffuse_rays(mesh, args.rays, seed=1) if trace else None
        base = None
        for beta in BUDGETS:
            build_ms, bvh = median_time(lambda: trbvh.build(mesh.vertices, mesh.faces, builder=builder,
                                                            split_budget=beta, threads=args.threads), args.repeats)
            stats = bvh.stats
            perf = ray_throughput(bvh, *rays, args.repeats, args.threads) if trace else None
            if base is None:
                base = (build_ms, perf)
            row = [name, f"{beta:.1f}", f"{stats['split_references']:,} (+{stats['split_references'] / m - 1:.1%})",
                   f"{stats['references']:,}", f"{bvh.sah_cost():.2f}"]
            if trace:
                row.append(f"{perf:.2f} ({perf / base[1]:.2f}x)")
            row += [f"{build_ms:.1f} ({build_ms / base[0]:.2f}x)", f"{stats['times_ms'].get('presplit', 0.0):.1f}"]
            rows.append(row)
            summary[(name, beta)] = (build_ms / base[0], perf / base[1] if trace else None)

    header = ["scene", "β", "references before collapse", "references after collapse", "SAH"]
    if trace:
        header.append("Mrays/s (vs β=0)")
    header += ["build ms (vs β=0)", "presplit ms"]
    threads = args.threads if args.threads else "all"
    targets = []
    for name in ("sponza", "sibenik"):
        if (name, 0.3) in summary:
            build_ratio, perf_ratio = summary[(name, 0.3)]
            gain = f"ray throughput {perf_ratio - 1:+.1%} (target >= +10%), " if perf_ratio is not None else ""
            targets.append(f"- {name}, β = 0.3: {gain}build time {build_ratio:.2f}x (target <= 1.3x)")
    body = (f"Builder {builder}, {threads} threads; medians of {args.repeats} runs after a warm-up"
            + (f"; {args.rays:,} diffuse rays per scene" if trace else "; no ray queries in this build")
            + f"; demo scene of {args.demo_triangles:,} triangles. References before the collapse count the "
            "builder's input (triangles plus pieces; Eq. 2 counts these), after it the prim_ids of the final BVH "
            "(repeats of a triangle within a leaf merged).\n\n" + table(header, rows)
            + ("\n\nTargets (paper Table 4: about +14% on average at 30% splits):\n" + "\n".join(targets)
               if targets else ""))
    write_report("presplit", "Triangle pre-splitting (§5, Table 4)", body)


if __name__ == "__main__":
    main()
