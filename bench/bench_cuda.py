"""CUDA backend: GPU time of each stage (CUDA events), end-to-end build time, Mtris/s, peak device memory and SAH
for LBVH, TRBVH (n = 7, 3 rounds, γ = 7 doubled) and TRBVH with 30% pre-splits, on dragon and on dragon tiled
12 times (translated copies, ≈10.5M triangles); and TRBVH's build time with pre-splitting (§5, β = 0, 0.1, 0.3,
0.5, the budgets taking turns) on sponza, sibenik, dragon and the demo scene. Inputs are already on the GPU (CuPy
arrays), as in a renderer.

Stage times are medians over --repeats builds (at least 10) after --warmup builds; "events" is the GPU time from
the first stage's start to the end of the last (the copy of the mesh the BVH keeps for its trace copy), "wall" the
host time of the whole trbvh.build() call. The trace copy (the arrays ray queries read) is made at a BVH's first
ray query, as on the CPU; its GPU time, the median over the same builds, has a column of its own.
Peak memory is the backend pool's high-water mark during a build, output included; "working" leaves out the
radix sort's temporaries (its second key/value buffers and CUB's scratch) and the output BVH, as §6 of the paper
counts memory (the intermediate tree and what the build needs beside it).
Usage: python bench/bench_cuda.py [--repeats 10] [--warmup 3] [--tiles 12]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import trbvh
from common import load, table, write_report

STAGES = ["validate", "references", "presplit", "morton", "sort", "hierarchy", "fit", "optimize", "collapse",
          "mesh_copy"]
TITLE = "CUDA backend: build time per stage and memory"
CONFIGS = [("lbvh", dict(builder="lbvh")),
           ("trbvh", dict(builder="trbvh", treelet_size=7, rounds=3, gamma=7, gamma_growth=2)),
           ("trbvh β=0.3", dict(builder="trbvh", split_budget=0.3))]


def tiled(mesh: trbvh.Mesh, tiles: int) -> trbvh.Mesh:
    """`tiles` translated copies of a mesh on a grid of 4 columns, 10% apart."""
    v, f = mesh.vertices, mesh.faces
    step = (v.max(axis=0) - v.min(axis=0)) * 1.1
    offsets = [np.array([i % 4, 0, i // 4], np.float32) * step for i in range(tiles)]
    vertices = np.concatenate([v + o for o in offsets]).astype(np.float32)
    faces = np.concatenate([f + k * v.shape[0] for k in range(tiles)]).astype(np.int32)
    return trbvh.Mesh(vertices, faces)


def measure(vertices, faces, config: dict, repeats: int, warmup: int):
    for _ in range(warmup):
        trbvh.build(vertices, faces, device="cuda", **config)
    walls, runs, trace_copies, bvh = [], [], [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        bvh = trbvh.build(vertices, faces, device="cuda", **config)
        walls.append((time.perf_counter() - t0) * 1e3)
        runs.append(dict(bvh._native.stage_ms))
        bvh._native.trace  # the trace copy, as the first ray query makes it
        trace_copies.append(bvh._native.trace_copy_ms)
    stages = {k: statistics.median(r.get(k, 0.0) for r in runs) for k in STAGES}
    events = statistics.median(sum(r.values()) for r in runs)
    spread = (min(walls), max(walls))
    return stages, events, statistics.median(walls), spread, statistics.median(trace_copies), bvh


def card_name() -> str:
    import cupy

    props = cupy.cuda.runtime.getDeviceProperties(cupy.cuda.Device().id)
    name = props["name"]
    return name.decode() if isinstance(name, bytes) else str(name)


SPLIT_SCENES = ["sponza", "sibenik", "dragon", "demo"]
BUDGETS = [0.0, 0.1, 0.3, 0.5]


def presplit_rows(args) -> list[list]:
    """TRBVH at each pre-split budget, the budgets taking turns build by build: events and pre-split medians."""
    import cupy

    rows = []
    for name in SPLIT_SCENES:
        mesh = load(name)
        dv, df = cupy.asarray(mesh.vertices), cupy.asarray(mesh.faces)
        for beta in BUDGETS:
            for _ in range(args.warmup):
                trbvh.build(dv, df, device="cuda", builder="trbvh", split_budget=beta)
        events = {b: [] for b in BUDGETS}
        presplit = {b: [] for b in BUDGETS}
        references = {}
        for _ in range(args.repeats):
            for beta in BUDGETS:
                bvh = trbvh.build(dv, df, device="cuda", builder="trbvh", split_budget=beta)
                st = dict(bvh._native.stage_ms)
                events[beta].append(sum(st.values()))
                presplit[beta].append(st.get("presplit", 0.0))
                references[beta] = bvh.stats["split_references"]
        base = statistics.median(events[0.0])
        for beta in BUDGETS:
            e = statistics.median(events[beta])
            rows.append([name, f"{beta:.1f}", f"{references[beta]:,}", f"{e:.3f} ({e / base:.2f}x)",
                         f"{statistics.median(presplit[beta]):.3f}" if beta else "–"])
            print(rows[-1], flush=True)
        del dv, df
        cupy.get_default_memory_pool().free_all_blocks()
    return rows


def summary(args, summary_rows, stage_rows, round_rows, split_rows) -> str:
    return (f"GPU: **{card_name()}** ({trbvh.build_info().get('cuda_runtime_version')} runtime, "
            f"sm_{trbvh.build_info().get('cuda_architectures')}). Median of {args.repeats} builds after "
            f"{args.warmup} warm-ups; inputs already in device memory.\n\n"
            + table(["scene", "triangles", "builder", "wall ms (min–max)", "events ms", "Mtris/s (wall)",
                     "Mtris/s (events)", "peak MiB", "peak B/tri", "working B/tri", "SAH", "references",
                     "trace copy ms (first query)"],
                    summary_rows)
            + "\n\nGPU ms per stage (CUDA events, median):\n\n"
            + table(["scene", "builder"] + STAGES + ["events total"], stage_rows)
            + ("\n\nThe optimization stage on dragon (GPU ms, median):\n\n"
               + table(["treelet rounds", "optimize ms", "build wall ms", "SAH"], round_rows) if round_rows else "")
            + ("\n\nTRBVH with pre-splitting (§5): events ms, the median of the builds at each budget (the budgets "
               "taking turns), against β = 0 (target: at most 1.3x at β = 0.3):\n\n"
               + table(["scene", "β", "references", "events ms (vs β=0)", "presplit ms"], split_rows)
               if split_rows else "")
            + "\n\nTargets (H100): TRBVH dragon ≤ 1.5 ms end to end; TRBVH ≥ 800 Mtris/s and LBVH ≥ 3000 Mtris/s at "
              "≈10M triangles; working memory ≤ 112 B/triangle besides the sort's temporaries.")


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=10)
    parser.add_argument("--warmup", type=int, default=3)
    parser.add_argument("--tiles", type=int, default=12)
    parser.add_argument("--skip-experiments", action="store_true",
                        help="leave out the treelet-round experiments on dragon")
    args = parser.parse_args()
    if not trbvh.cuda_available():
        raise SystemExit("bench_cuda: no CUDA device (trbvh.cuda_available() is False)")
    import cupy

    dragon = load("dragon")
    scenes = [("dragon", dragon), (f"dragon×{args.tiles}", tiled(dragon, args.tiles))]
    stage_rows, summary_rows = [], []
    for name, mesh in scenes:
        m = mesh.num_triangles
        dv, df = cupy.asarray(mesh.vertices), cupy.asarray(mesh.faces)
        for label, config in CONFIGS:
            stages, events, wall, spread, trace_copy, bvh = measure(dv, df, config, args.repeats, args.warmup)
            native = bvh._native
            stage_rows.append([name, label] + [f"{stages[s]:.3f}" if stages[s] else "–" for s in STAGES]
                              + [f"{events:.3f}"])
            summary_rows.append([
                name, f"{m:,}", label, f"{wall:.3f} ({spread[0]:.3f}–{spread[1]:.3f})", f"{events:.3f}",
                f"{m / wall / 1e3:.0f}", f"{m / events / 1e3:.0f}",
                f"{native.peak_device_bytes / 2**20:.0f}", f"{native.peak_device_bytes / m:.0f}",
                f"{native.peak_working_bytes / m:.0f}", f"{bvh.sah_cost():.2f}", f"{bvh.stats['references']:,}",
                f"{trace_copy:.3f}"])
            print(summary_rows[-1], flush=True)
        del dv, df
        cupy.get_default_memory_pool().free_all_blocks()
        trbvh._core.cuda_release_memory()

    split_rows = presplit_rows(args)
    if args.skip_experiments:
        write_report("cuda", TITLE, summary(args, summary_rows, stage_rows, [], split_rows))
        return
    # Where the optimization's time goes on dragon: each round's share, and the top of the tree alone (a γ
    # that leaves only the few treelets near the root, which one warp after another processes in turn).
    dv, df = cupy.asarray(dragon.vertices), cupy.asarray(dragon.faces)
    round_rows = []
    for label, config in [("1 round (γ = 7)", dict(rounds=1)), ("2 rounds (γ = 7, 14)", dict(rounds=2)),
                          ("3 rounds (γ = 7, 14, 28)", dict(rounds=3)),
                          ("3 rounds, γ = 4096 (top only)", dict(rounds=3, gamma=4096)),
                          ("3 rounds, n = 5", dict(rounds=3, treelet_size=5, gamma=7)),
                          ("3 rounds, n = 8", dict(rounds=3, treelet_size=8, gamma=8))]:
        stages, events, wall, _, _, bvh = measure(dv, df, dict(builder="trbvh", **config), args.repeats, args.warmup)
        round_rows.append([label, f"{stages['optimize']:.3f}", f"{wall:.3f}", f"{bvh.sah_cost():.2f}"])
        print(round_rows[-1], flush=True)
    del dv, df

    write_report("cuda", TITLE, summary(args, summary_rows, stage_rows, round_rows, split_rows))


if __name__ == "__main__":
    main()
