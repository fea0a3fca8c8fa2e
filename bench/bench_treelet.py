"""Treelet restructuring (paper §4): SAH and build time per stage of LBVH and TRBVH on the demo scene and the shared
scenes, the gap to a sweep SAH builder, and the effect of the treelet size n, the number of rounds and γ (Fig. 5).

Times are medians of --repeats builds after a warm-up, at --threads threads (2 by default, the machine of the
targets); SAH is Eq. 1 with Ci = 1.2, Ct = 1 over the final tree. Writes bench/out/treelet.md.
Usage: python bench/bench_treelet.py [--repeats 5] [--threads 2] [--study dragon,sponza]
"""

from __future__ import annotations

import argparse
import statistics

import trbvh
from common import EMBREE_BINNED_SAH, available_scenes, load, median_stages, table, write_report
from embree_builds import embree_build_ms

LBVH_STAGES = ["references", "morton", "sort", "subtrees", "top"]
PAPER_DRAGON = {"lbvh": 70.00, "trbvh": 60.41, "sweep": 56.74}  # Table 3


def timed(mesh, repeats: int, threads: int, **kwargs):
    """(per-stage medians in ms, the last Bvh) of `repeats` builds after a warm-up."""
    return median_stages(lambda: trbvh.build(mesh.vertices, mesh.faces, threads=threads, **kwargs), repeats)


def stage_table(meshes: dict, repeats: int, threads: int) -> tuple[str, dict]:
    rows, sah = [], {}
    for name, mesh in meshes.items():
        for builder in ("lbvh", "trbvh"):
            stages, bvh = timed(mesh, repeats, threads, builder=builder)
            sah[name, builder] = bvh.sah_cost()
            lbvh_ms = sum(stages.get(s, 0.0) for s in LBVH_STAGES)
            rows.append([name, f"{mesh.num_triangles:,}", builder, f"{bvh.sah_cost():.2f}", f"{lbvh_ms:.1f}",
                         f"{stages.get('optimize', 0.0):.1f}",
                         f"{stages['collapse']:.1f}" if "collapse" in stages else "in LBVH stages",
                         f"{stages['total']:.1f}"])
    header = ["scene", "triangles", "builder", "SAH", "LBVH stages ms", "optimize ms", "collapse ms", "total ms"]
    return table(header, rows), sah


def embree_table(meshes: dict, repeats: int, threads: int) -> str:
    """Our LBVH and TRBVH builds beside Embree's Morton and binned builds of the same mesh, taking turns round by
    round so that the machine's drifting speed moves all alike; each turn is a warm-up build and a timed one. Times
    are the medians of the rounds, ratios the medians of the rounds' ratios."""
    rows = []
    med = statistics.median
    for name, mesh in meshes.items():
        times = {"lbvh": [], "morton": [], "trbvh": [], "binned": []}
        for _ in range(repeats):
            for builder, quality in (("lbvh", "morton"), ("trbvh", "binned")):
                ours, _ = timed(mesh, 1, threads, builder=builder)
                theirs = embree_build_ms(mesh.vertices, mesh.faces, quality, threads, repeats=1)
                if theirs is None:
                    return "Embree is not installed (embreex): no reference build times."
                times[builder].append(ours["total"])
                times[quality].append(theirs)
        lbvh_ratio = med(a / b for a, b in zip(times["lbvh"], times["morton"]))
        trbvh_ratio = med(a / b for a, b in zip(times["trbvh"], times["binned"]))
        rows.append([name, f"{med(times['lbvh']):.1f}", f"{med(times['morton']):.1f}", f"{lbvh_ratio:.2f}",
                     f"{med(times['trbvh']):.1f}", f"{med(times['binned']):.1f}", f"{trbvh_ratio:.2f}"])
    return table(["scene", "LBVH ms", "Embree Morton ms", "LBVH / Embree Morton", "TRBVH ms", "Embree binned ms",
                  "TRBVH / Embree binned"], rows)


def gap_table(meshes: dict, sah: dict) -> str:
    rows = []
    for name, mesh in meshes.items():
        sweep = trbvh.build(mesh.vertices, mesh.faces, builder="sweep_sah").sah_cost()
        embree = EMBREE_BINNED_SAH.get(name)
        t, lb = sah[name, "trbvh"], sah[name, "lbvh"]
        rows.append([name, f"{lb:.2f}", f"{t:.2f}", f"{sweep:.2f}", f"{t / sweep:.3f}",
                     f"{embree:.1f}" if embree else "–", f"{t / embree:.3f}" if embree else "–"])
    return table(["scene", "LBVH", "TRBVH", "SweepSAH", "TRBVH / SweepSAH", "Embree binned", "TRBVH / Embree"], rows)


def parameter_rows(mesh, name: str, settings: list[dict], repeats: int, threads: int, base_ms: float) -> list:
    rows = []
    for kw in settings:
        stages, bvh = timed(mesh, repeats, threads, builder="trbvh", **kw)
        label = ", ".join(f"{k}={v}" for k, v in kw.items()) or "defaults"
        rows.append([name, label, f"{bvh.sah_cost():.2f}", f"{stages['optimize']:.1f}",
                     f"{stages['total']:.1f}", f"{stages['optimize'] / base_ms:.2f}"])
    return rows


def study(mesh, name: str, repeats: int, threads: int) -> dict[str, str]:
    base, _ = timed(mesh, repeats, threads, builder="trbvh")
    base_ms = base["optimize"]
    header = ["scene", "setting", "SAH", "optimize ms", "total ms", "optimize / defaults"]
    groups = {
        "treelet size n (γ = n, 3 rounds)": [dict(treelet_size=n, gamma=n) for n in (5, 6, 7, 8)],
        "rounds (n = 7, γ = 7 doubled)": [dict(rounds=r) for r in (1, 2, 3, 4)],
        "initial γ (Fig. 5b; doubled each round)": [dict(gamma=g) for g in (7, 14, 28, 56)],
        "adaptive γ (Fig. 5c): growth 2 against a fixed γ": [dict(gamma_growth=1), dict(gamma_growth=2)],
        "settings towards a sweep builder": [dict(treelet_size=8, gamma=8), dict(rounds=5),
                                             dict(rounds=5, gamma_growth=1),
                                             dict(treelet_size=8, gamma=8, rounds=5, gamma_growth=1)],
    }
    return {title: table(header, parameter_rows(mesh, name, kws, repeats, threads, base_ms))
            for title, kws in groups.items()}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--study", default="dragon,sponza", help="scenes for the parameter study")
    args = parser.parse_args()

    meshes = {name: load(name) for name in ["demo"] + available_scenes()}
    stages, sah = stage_table(meshes, args.repeats, args.threads)
    body = (f"Build time per stage at {args.threads} threads, ms, median of {args.repeats} builds after a warm-up "
            "(LBVH stages: references, Morton codes, sort, hierarchy and fit by subtrees, top of the tree; the plain "
            "LBVH collapses its subtrees in those stages too). TRBVH = LBVH + 3 rounds of n = 7 treelets with γ = 7 "
            "doubled per round + Eq. 2 collapse. The total is the build's stages (validation and "
            "the mesh copy a Bvh keeps included); the trace copy (the ray-query layout) is made on the first query "
            "and timed in the LBVH report.\n\n" + stages)
    if "dragon" in meshes:
        body += (f"\n\nPaper, Table 3, DRAGON: LBVH {PAPER_DRAGON['lbvh']}, TRBVH {PAPER_DRAGON['trbvh']} "
                 f"(ours {sah['dragon', 'trbvh']:.2f}, {100 * (sah['dragon', 'trbvh'] / PAPER_DRAGON['trbvh'] - 1):+.2f}%), "
                 f"SweepSAH {PAPER_DRAGON['sweep']}.")
    body += (f"\n\n### Build time against Embree's builders\n\nEmbree 4 (the library embreex ships) at {args.threads} "
             "threads, its Morton builder (build quality low) and its binned SAH builder (medium) (bench/embree_builds.py), "
             f"taking turns with our builds over {args.repeats} rounds, each turn a warm-up build and a timed one; "
             "medians of the rounds, ratios the medians of the rounds' ratios.\n\n"
             + embree_table(meshes, args.repeats, args.threads))
    body += "\n\n### SAH against a sweep SAH builder and Embree's binned builder\n\n" + gap_table(meshes, sah)
    for name in args.study.split(","):
        if name not in meshes:
            continue
        for title, text in study(meshes[name], name, args.repeats, args.threads).items():
            body += f"\n\n### {name}: {title}\n\n{text}"
    write_report("treelet", "Treelet restructuring: SAH and build time", body)


if __name__ == "__main__":
    main()
