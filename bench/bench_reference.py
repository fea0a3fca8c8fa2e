"""The paper's baselines, SweepSAH and SBVH: build time and SAH on the shared scenes.

Build time is the wall time of trbvh.build() (everything from the triangles to the final BVH), median of several builds
after a warm-up, at 1 and 2 threads. SAH is Eq. 1 (Ci = 1.2, Ct = 1) after the Eq. 2 collapse, beside Embree's binned
builder (../shared/scenes/README.md) and, for DRAGON, the paper's Tables 3 and 4 (measured there on 4 CPU cores).
Usage: python bench/bench_reference.py [--repeats 3] [--scenes bunny,sponza,...]
"""

from __future__ import annotations

import argparse

import trbvh
from common import EMBREE_BINNED_SAH, available_scenes, load, median_time, table, write_report

BUILDERS = ("sweep_sah", "sbvh")
# Paper, Tables 3 and 4, DRAGON (870K triangles): SAH and build time (CPU, 4 cores); SBVH made 5% splits.
PAPER_DRAGON = {"sweep_sah": (56.74, "3 s"), "sbvh": (55.59, "20 s")}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--scenes", default=",".join(available_scenes()))
    args = parser.parse_args()

    time_rows, sah_rows = [], []
    for name in args.scenes.split(","):
        mesh = load(name)
        m = mesh.num_triangles
        sah = {}
        for builder in BUILDERS:
            ms = {}
            for threads in (1, 2):
                ms[threads], bvh = median_time(lambda: trbvh.build(mesh.vertices, mesh.faces, builder=builder,
                                                                   threads=threads), args.repeats)
            stats = bvh.stats
            sah[builder] = bvh.sah_cost()
            refs = stats["split_references"]
            time_rows.append([name, f"{m:,}", builder, f"{ms[1]:.0f}", f"{ms[2]:.0f}", f"{ms[1] / ms[2]:.2f}",
                              f"{m / ms[2] / 1e3:.2f}", f"{refs:,}", f"{100 * (refs - m) / m:.1f}%"])
        ref = EMBREE_BINNED_SAH.get(name)
        paper = [f"{PAPER_DRAGON[b][0]:.2f}" if name == "dragon" else "–" for b in BUILDERS]
        sah_rows.append([name, f"{sah['sweep_sah']:.2f}", f"{sah['sbvh']:.2f}",
                         f"{sah['sbvh'] / sah['sweep_sah']:.3f}", f"{ref:.1f}" if ref else "–",
                         f"{sah['sweep_sah'] / ref:.3f}" if ref else "–"] + paper)
    paper_times = ", ".join(f"{b} {PAPER_DRAGON[b][1]}" for b in BUILDERS)
    body = (f"Build time in ms, median of {args.repeats} builds after a warm-up (the whole trbvh.build()); "
            "references: those the builder partitioned (SBVH: triangles plus duplicates, before the collapse merges "
            f"repeats within a leaf). The paper's DRAGON build times on 4 CPU cores: {paper_times}.\n\n"
            + table(["scene", "triangles", "builder", "1 thread ms", "2 threads ms", "speed-up", "Mtris/s (2 thr)",
                     "references", "splits"], time_rows)
            + "\n\nSAH cost (Eq. 1, Ci = 1.2, Ct = 1, Eq. 2 collapse), beside Embree 3.13's binned builder and the "
            "paper's DRAGON figures (Tables 3 and 4).\n\n"
            + table(["scene", "SweepSAH", "SBVH", "SBVH / SweepSAH", "Embree binned", "SweepSAH / Embree",
                     "paper SweepSAH", "paper SBVH"], sah_rows))
    write_report("reference", "Reference builders: SweepSAH and SBVH", body)


if __name__ == "__main__":
    main()
