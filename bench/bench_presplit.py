"""Triangle pre-splitting (paper §5) in the shape of Table 4: split budgets β = 0, 0.1, 0.3, 0.5 on sponza, sibenik,
dragon and the demo scene; references, SAH cost (and its two parts: internal nodes and triangle tests), ray
throughput on diffuse rays and build time.

The builder is trbvh when it exists (the paper's Table 4 measures its own builder), else lbvh. Build time is the
median wall time of build() (everything from receiving the triangles to being ready to cast rays), ray throughput
the median of closest-hit runs of --rays diffuse bounce rays (trbvh.rays.diffuse_rays, §6's workload), the same rays
for every β of a scene; --repeats rounds after a warm-up round, the budgets taking turns in each round (in ray
tracing, on each of 10 slices of the rays). Ratios are to β = 0 in the same round (medians of the rounds' ratios).
Ray columns appear once Bvh.intersect exists. A second table gives the same pre-split references under LBVH and
SweepSAH, and SBVH, on sponza and sibenik. About 2 minutes on 2 cores.
Usage: python bench/bench_presplit.py [--repeats 5] [--rays 500000] [--threads N] [--demo-triangles 1000000]
"""

from __future__ import annotations

import argparse
import inspect
import statistics
import time

import numpy as np
import trbvh
from common import available_scenes, load, table, write_report

BUDGETS = (0.0, 0.1, 0.3, 0.5)
SCENES = ("sponza", "sibenik", "dragon", "demo")
# The same pre-split references under other builders (§5: the pass can feed any builder), beside SBVH's splits
# chosen by SAH: whether a scene's gain or loss lies in the references themselves or in the builder.
BUILDER_SCENES = ("sponza", "sibenik")
BUILDER_CONFIGS = (("lbvh", 0.0), ("lbvh", 0.3), ("sweep_sah", 0.0), ("sweep_sah", 0.3), ("sbvh", 0.0))


def timed_ms(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return (time.perf_counter() - t0) * 1e3


def sah_parts(bvh, ci: float = 1.2, ct: float = 1.0) -> tuple[float, float]:
    """Eq. 1's two sums over the final tree: Ci·ΣA(internal)/A(root) and Ct·ΣA(leaf)·|leaf|/A(root) (the build's
    default Ci and Ct). Splitting adds nodes (the first grows) to make leaf boxes tighter (the second falls)."""
    arrays = bvh.to_numpy()
    e = (arrays["bounds"][:, 1] - arrays["bounds"][:, 0]).astype(np.float64)
    area = e[:, 0] * e[:, 1] + e[:, 1] * e[:, 2] + e[:, 2] * e[:, 0]
    area = area / area[0] if area[0] > 0 else np.ones_like(area)
    leaf = arrays["children"][:, 0] < 0
    return ci * float(area[~leaf].sum()), ct * float((area[leaf] * arrays["prim_count"][leaf]).sum())


def trace_round(bvhs: dict, rays, threads, chunks: int = 10) -> dict:
    """Seconds each BVH takes for all the rays, traced in `chunks` slices with the budgets taking turns on every slice
    (in an order rotated from slice to slice), so that a drift of the machine's speed within the round hits every
    budget alike."""
    bounds = np.linspace(0, len(rays[0]), chunks + 1).astype(int)
    betas = list(bvhs)
    seconds = dict.fromkeys(betas, 0.0)
    for k in range(chunks):
        part = tuple(a[bounds[k]:bounds[k + 1]] for a in rays)
        for beta in betas[k % len(betas):] + betas[:k % len(betas)]:
            seconds[beta] += timed_ms(lambda: bvhs[beta].intersect(*part, threads=threads)) / 1e3
    return seconds


def builders_table(mesh, name: str, rays, repeats: int, threads) -> list[list[str]]:
    """BUILDER_CONFIGS on one scene: SAH, steps per ray and ray throughput, each builder's β = 0.3 against its own
    β = 0 and SBVH against SweepSAH at β = 0, the builds traced taking turns as in trace_round."""
    bvhs = {(b, beta): trbvh.build(mesh.vertices, mesh.faces, builder=b, split_budget=beta, threads=threads)
            for b, beta in BUILDER_CONFIGS if b in trbvh.BUILDERS}
    trace_s = {key: [] for key in bvhs}
    for round_ in range(repeats + 1):
        t = trace_round(bvhs, rays, threads)
        if round_ > 0:
            for key in bvhs:
                trace_s[key].append(t[key])
    steps = {key: float(bvh.intersect(*rays, threads=threads, count_steps=True).steps.mean())
             for key, bvh in bvhs.items()}
    rows = []
    for (b, beta), bvh in bvhs.items():
        base = ("sweep_sah", 0.0) if b == "sbvh" else (b, 0.0)
        perf = len(rays[0]) / statistics.median(trace_s[(b, beta)]) / 1e6
        ratio = statistics.median(x / y for x, y in zip(trace_s[base], trace_s[(b, beta)]))
        refs = bvh.stats["split_references"]
        rows.append([name, b, f"{beta:.1f}", f"{refs:,} (+{refs / mesh.num_triangles - 1:.1%})",
                     f"{bvh.sah_cost():.2f}", "{:.2f} + {:.2f}".format(*sah_parts(bvh)),
                     f"{steps[(b, beta)]:.1f} ({steps[(b, beta)] / steps[base]:.2f}x)", f"{perf:.2f} ({ratio:.2f}x)",
                     f"{base[0]} β={base[1]:.1f}"])
    return rows


def measure_scene(mesh, builder: str, rays, repeats: int, threads) -> list[dict]:
    """Build time and ray throughput for each budget. The budgets take turns in every round (their ray runs slice
    by slice, trace_round), so that a change of load on the machine hits all of them alike; medians over the rounds,
    after one warm-up round, and each ratio to β = 0 the median of the ratios within a round (the speed of this
    machine drifts)."""
    def build(beta):
        return trbvh.build(mesh.vertices, mesh.faces, builder=builder, split_budget=beta, threads=threads)

    bvhs = {beta: build(beta) for beta in BUDGETS}
    build_ms = {beta: [] for beta in BUDGETS}
    trace_s = {beta: [] for beta in BUDGETS}
    for round_ in range(repeats + 1):
        ms = {beta: timed_ms(lambda: build(beta)) for beta in BUDGETS}
        t = trace_round(bvhs, rays, threads) if rays is not None else None
        if round_ > 0:
            for beta in BUDGETS:
                build_ms[beta].append(ms[beta])
                if t is not None:
                    trace_s[beta].append(t[beta])
    count_steps = rays is not None and "count_steps" in inspect.signature(trbvh.Bvh.intersect).parameters
    base = BUDGETS[0]
    results = []
    for beta in BUDGETS:
        perf = len(rays[0]) / statistics.median(trace_s[beta]) / 1e6 if rays is not None else None
        perf_ratio = (statistics.median(b / s for b, s in zip(trace_s[base], trace_s[beta]))
                      if rays is not None else None)
        steps = (float(bvhs[beta].intersect(*rays, threads=threads, count_steps=True).steps.mean())
                 if count_steps else None)
        results.append({"beta": beta, "bvh": bvhs[beta], "build_ms": statistics.median(build_ms[beta]), "perf": perf,
                        "build_ratio": statistics.median(s / b for b, s in zip(build_ms[base], build_ms[beta])),
                        "perf_ratio": perf_ratio, "steps": steps})
    return results


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--rays", type=int, default=500_000)
    parser.add_argument("--threads", type=int, default=None, help="CPU threads for builds and rays (default: all)")
    parser.add_argument("--demo-triangles", type=int, default=1_000_000)
    parser.add_argument("--scenes", default=",".join(SCENES))
    args = parser.parse_args()

    builder = "trbvh" if "trbvh" in trbvh.BUILDERS else "lbvh"
    trace = hasattr(trbvh.Bvh, "intersect") and hasattr(trbvh, "rays")
    wanted = args.scenes.split(",")
    scenes = [s for s in wanted if s == "demo" or s in available_scenes()]

    rows, summary, builder_rows = [], {}, []
    for name in scenes:
        mesh = trbvh.demo_scene(args.demo_triangles) if name == "demo" else load(name)
        m = mesh.num_triangles
        rays = trbvh.rays.diffuse_rays(mesh, args.rays, seed=1) if trace else None
        results = measure_scene(mesh, builder, rays, args.repeats, args.threads)
        base = results[0]
        for r in results:
            bvh, stats = r["bvh"], r["bvh"].stats
            row = [name, f"{r['beta']:.1f}",
                   f"{stats['split_references']:,} (+{stats['split_references'] / m - 1:.1%})",
                   f"{stats['references']:,}", f"{bvh.sah_cost():.2f}", "{:.2f} + {:.2f}".format(*sah_parts(bvh))]
            if trace:
                row.append(f"{r['perf']:.2f} ({r['perf_ratio']:.2f}x)")
            if base["steps"] is not None:
                row.append(f"{r['steps']:.1f} ({r['steps'] / base['steps']:.2f}x)")
            row += [f"{r['build_ms']:.1f} ({r['build_ratio']:.2f}x)",
                    f"{stats['times_ms'].get('presplit', 0.0):.1f}"]
            rows.append(row)
            steps_ratio = r["steps"] / base["steps"] if base["steps"] is not None else None
            summary[(name, r["beta"])] = (r["build_ratio"], r["perf_ratio"], steps_ratio)
        if trace and name in BUILDER_SCENES:
            builder_rows += builders_table(mesh, name, rays, args.repeats, args.threads)

    header = ["scene", "β", "references before collapse", "references after collapse", "SAH",
              "SAH internal + leaves"]
    if trace:
        header.append("Mrays/s (vs β=0)")
    if rows and len(rows[0]) > len(header) + 2:
        header.append("steps/ray (vs β=0)")
    header += ["build ms (vs β=0)", "presplit ms"]
    threads = args.threads if args.threads else "all"
    targets = []
    for name in ("sponza", "sibenik"):
        if (name, 0.3) in summary:
            build_ratio, perf_ratio, steps_ratio = summary[(name, 0.3)]
            steps = f", steps/ray {steps_ratio:.2f}x" if steps_ratio is not None else ""
            gain = f"ray throughput {perf_ratio - 1:+.1%} (target >= +10%{steps}), " if perf_ratio is not None else ""
            targets.append(f"- {name}, β = 0.3: {gain}build time {build_ratio:.2f}x (target <= 1.3x)")
    body = (f"Builder {builder}, {threads} threads; medians of {args.repeats} rounds after a warm-up round, budgets "
            "taking turns (in ray tracing on each of 10 slices of the rays)"
            + ", ratios to β = 0 the medians of the ratios within a round"
            + (f"; {args.rays:,} diffuse rays per scene" if trace else "; no ray queries in this build")
            + f"; demo scene of {args.demo_triangles:,} triangles. Steps per ray (where the ray queries count them) are "
            "the nodes a ray visits, leaves included: a measure of tree quality that load on the machine leaves alone. "
            "References before the collapse count the "
            "builder's input (triangles plus pieces; Eq. 2 counts these), after it the prim_ids of the final BVH "
            "(repeats of a triangle within a leaf merged). SAH internal + leaves splits Eq. 1 into "
            "Ci·ΣA(internal)/A(root) and Ct·ΣA(leaf)·|leaf|/A(root): splitting trades more nodes for tighter leaf "
            "boxes, so the SAH can rise where rays still get faster (as in the paper's Table 4 for CONFERENCE and "
            "SANMIGUEL).\n\n" + table(header, rows)
            + ("\n\nTargets (paper Table 4: about +14% on average at 30% splits):\n" + "\n".join(targets)
               if targets else "")
            + ("\n\nThe same references under other builders, and SBVH (its splits chosen by SAH, sbvh_alpha 1e-5), "
               "traced taking turns (steps and Mrays/s against the row named in the last column):\n\n"
               + table(["scene", "builder", "β", "references", "SAH", "SAH internal + leaves", "steps/ray (vs base)",
                        "Mrays/s (vs base)", "base"], builder_rows) if builder_rows else ""))
    write_report("presplit", "Triangle pre-splitting (§5, Table 4)", body)


if __name__ == "__main__":
    main()
