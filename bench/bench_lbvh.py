"""LBVH: time per stage (Morton, sort, hierarchy, fit, collapse) and SAH, on the demo scene and the shared scenes.

Medians of 5 builds after a warm-up, at 1 and 2 threads; Mtris/s per stage. Embree's build (scene commit through
embreex, its default builder) is timed on the same mesh in the same run as a reference.
Usage: python bench/bench_lbvh.py [--repeats 5]
"""

from __future__ import annotations

import argparse

import numpy as np

import trbvh
from common import EMBREE_BINNED_SAH, available_scenes, load, median_stages, median_time, table, write_report

STAGES = ["references", "morton", "sort", "hierarchy", "fit", "collapse"]


def embree_build_ms(mesh, repeats: int) -> float | None:
    try:
        from embreex import rtcore_scene, mesh_construction
    except ImportError:
        return None
    tri = mesh.vertices[mesh.faces].astype(np.float32)
    origin = np.zeros((1, 3), np.float32)
    direction = np.ones((1, 3), np.float32)

    def build():
        scene = rtcore_scene.EmbreeScene()
        mesh_construction.TriangleMesh(scene, tri)
        scene.run(origin, direction)  # the BVH is built on the first query
        return scene

    return median_time(build, repeats)[0]


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()

    stage_rows, sah_rows = [], []
    for name in ["demo"] + available_scenes():
        mesh = load(name)
        m = mesh.num_triangles
        for threads in (1, 2):
            stages, bvh = median_stages(lambda: trbvh.build(mesh.vertices, mesh.faces, builder="lbvh",
                                                            threads=threads), args.repeats)
            cells = [f"{stages[s]:.1f} ({m / stages[s] / 1e3:.0f})" for s in STAGES]
            stage_rows.append([name, f"{m:,}", threads] + cells + [f"{stages['total']:.1f}",
                                                                    f"{m / stages['total'] / 1e3:.1f}"])
        embree = embree_build_ms(mesh, args.repeats)
        ref = EMBREE_BINNED_SAH.get(name)
        sah = bvh.sah_cost()
        sah_rows.append([name, f"{m:,}", f"{sah:.2f}", f"{ref:.1f}" if ref else "–",
                         f"{sah / ref:.3f}" if ref else "–", f"{embree:.1f}" if embree else "–",
                         f"{stages['total']:.1f}"])
    body = ("Stage times in ms (Mtris/s in brackets), median of "
            f"{args.repeats} builds after a warm-up.\n\n"
            + table(["scene", "triangles", "threads"] + STAGES + ["total ms", "Mtris/s"], stage_rows)
            + "\n\nSAH cost (Eq. 1, Ci = 1.2, Ct = 1) of the LBVH with the Eq. 2 collapse, beside Embree's binned "
            "builder (figures from ../shared/scenes/README.md); Embree's default build through embreex timed in "
            "this run, and our 2-thread build.\n\n"
            + table(["scene", "triangles", "LBVH SAH", "Embree binned SAH", "ratio", "Embree build ms (2 thr)",
                     "LBVH build ms (2 thr)"], sah_rows))
    write_report("lbvh", "LBVH build: stages and SAH", body)


if __name__ == "__main__":
    main()
