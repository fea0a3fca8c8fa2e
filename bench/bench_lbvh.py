"""LBVH: time per stage and SAH, on the demo scene and the shared scenes, beside Embree's Morton and binned builds
timed in the same run. The stages: validate, references, Morton codes, sort, then the hierarchy, fit and collapse
of every subtree below a few thousand leaves in one pass, each emitted straight to its place ("subtrees"), and the
nodes above them ("top"); last the copy of the mesh that ray queries will read.

Medians of 5 builds after a warm-up, at 1 and 2 threads; Mtris/s per stage. A build ends with the copy of the mesh
that the trace copy (the layout ray queries read) is made from on the first ray query: each timed build is followed
by one query, so that the trace copy is timed too, and totals are given without it (the build) and with it (build and
first query's set-up). Embree's Morton (its fastest) and binned SAH builds (bench/embree_builds.py) take turns with
ours at 2 threads, round by round, so that the machine's drifting speed moves both alike, each turn a warm-up build
and a timed one; the ratio is the median of the rounds' ratios. About a minute on 2 cores.
Usage: python bench/bench_lbvh.py [--repeats 5]
"""

from __future__ import annotations

import argparse
import statistics

import numpy as np

import trbvh
from common import EMBREE_BINNED_SAH, available_scenes, load, table, write_report
from embree_builds import available as embree_available
from embree_builds import embree_build_ms

STAGES = ["validate", "references", "morton", "sort", "subtrees", "top", "mesh_copy"]
ONE_RAY = (np.zeros((1, 3), np.float32), np.ones((1, 3), np.float32))


def build_and_trace_copy(mesh, threads: int) -> tuple[dict, trbvh.Bvh]:
    """One build and its trace copy (made by a one-ray query): the stage times, "trace_copy" among them."""
    bvh = trbvh.build(mesh.vertices, mesh.faces, builder="lbvh", threads=threads)
    bvh.occluded(*ONE_RAY, threads=threads)
    stats = bvh.stats
    return {**stats["times_ms"], "build": stats["total_ms"], "trace_copy": stats["trace_copy_ms"]}, bvh


def stage_medians(mesh, threads: int, repeats: int) -> tuple[dict, trbvh.Bvh]:
    build_and_trace_copy(mesh, threads)  # warm-up
    runs, bvh = [], None
    for _ in range(repeats):
        times, bvh = build_and_trace_copy(mesh, threads)
        runs.append(times)
    medians = {k: statistics.median(r.get(k, 0.0) for r in runs) for k in runs[0]}
    medians["with_trace_copy"] = statistics.median(r["build"] + r["trace_copy"] for r in runs)
    return medians, bvh


def against_embree(mesh, repeats: int) -> dict:
    """Our 2-thread build (with and without the trace copy) and Embree's Morton and binned builds, taking turns.
    Each turn is a warm-up build and a timed one, for Embree (embree_build_ms) and for us alike."""
    ours, ours_traced, morton, binned, ratio = [], [], [], [], []
    for _ in range(repeats):
        build_and_trace_copy(mesh, 2)
        times, _ = build_and_trace_copy(mesh, 2)
        ours.append(times["build"])
        ours_traced.append(times["build"] + times["trace_copy"])
        morton.append(embree_build_ms(mesh.vertices, mesh.faces, "morton", threads=2, repeats=1))
        binned.append(embree_build_ms(mesh.vertices, mesh.faces, "binned", threads=2, repeats=1))
        ratio.append(ours[-1] / morton[-1])
    med = statistics.median
    return {"ours": med(ours), "ours_traced": med(ours_traced), "morton": med(morton), "binned": med(binned),
            "ratio": med(ratio)}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()

    stage_rows, sah_rows = [], []
    for name in ["demo"] + available_scenes():
        mesh = load(name)
        m = mesh.num_triangles
        for threads in (1, 2):
            stages, bvh = stage_medians(mesh, threads, args.repeats)
            cells = [f"{stages[s]:.1f} ({m / stages[s] / 1e3:.0f})" for s in STAGES + ["trace_copy"]]
            stage_rows.append([name, f"{m:,}", threads] + cells + [
                f"{stages['build']:.1f}", f"{m / stages['build'] / 1e3:.1f}", f"{stages['with_trace_copy']:.1f}"])
        ref = EMBREE_BINNED_SAH.get(name)
        sah = bvh.sah_cost()
        row = [name, f"{m:,}", f"{sah:.2f}", f"{ref:.1f}" if ref else "–", f"{sah / ref:.3f}" if ref else "–"]
        if embree_available():
            e = against_embree(mesh, args.repeats)
            row += [f"{e['morton']:.1f}", f"{e['binned']:.1f}", f"{e['ours']:.1f}", f"{e['ours_traced']:.1f}",
                    f"{e['ratio']:.2f}"]
        else:
            row += ["–"] * 5
        sah_rows.append(row)
    body = ("Stage times in ms (Mtris/s in brackets), median of "
            f"{args.repeats} builds after a warm-up. mesh_copy: the copy of the mesh a build keeps for the trace "
            "copy; trace copy: made by the first ray query after the build (not part of the build); build ms: the "
            "build's stages summed; + trace copy: with the first query's trace copy.\n\n"
            + table(["scene", "triangles", "threads"] + STAGES + ["trace copy", "build ms", "Mtris/s",
                                                                  "+ trace copy ms"], stage_rows)
            + "\n\nSAH cost (Eq. 1, Ci = 1.2, Ct = 1) of the LBVH with the Eq. 2 collapse, beside Embree's binned "
            "builder (figures from ../shared/scenes/README.md); build times at 2 threads, Embree's Morton and binned "
            "builds (rtcCommitScene) taking turns with ours in each round, each turn a warm-up build and a timed one, "
            "medians; ratio: the median of the rounds' "
            "LBVH build / Embree Morton.\n\n"
            + table(["scene", "triangles", "LBVH SAH", "Embree binned SAH", "SAH ratio", "Embree Morton ms",
                     "Embree binned ms", "LBVH build ms", "LBVH + trace copy ms", "LBVH / Embree Morton"], sah_rows))
    write_report("lbvh", "LBVH build: stages and SAH, beside Embree's Morton and binned builds", body)


if __name__ == "__main__":
    main()
