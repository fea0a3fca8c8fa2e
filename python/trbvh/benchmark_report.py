"""The Markdown report of `trbvh bench`: tables in the shape of the paper's Tables 3 and 4, the per-thread
comparison with Embree, and the crossover ranges of Fig. 4 beside the paper's."""

from __future__ import annotations

import numpy as np

from .crossover import Candidate, Range, best_ranges, best_ranges_on_grid, describe_ranges, relative_curves

TABLE3 = ("sweep_sah", "trbvh", "lbvh")
TABLE4 = ("sbvh", "trbvh", "trbvh_split")
PAPER_RANGES = ("On the GPU the paper (Fig. 4, average of 20 scenes, GTX Titan) finds: without splitting LBVH below "
                "7M rays per frame, TRBVH 7M–25G, SweepSAH (CPU) beyond 25G (Bittner beyond 150G); with splitting "
                "TRBVH (30% splits) 7M–60G, SBVH (CPU) beyond 60G.")
GRID = np.logspace(4, 12, 801)


def _runs(n: int, what: str = "run") -> str:
    return f"{n} {what}" if n == 1 else f"{n} {what}s"


def format_ms(ms: float) -> str:
    """Build times as the paper writes them: '9 ms', '56 ms', '3.1 s'."""
    if ms >= 1000:
        return f"{ms / 1e3:.1f} s"
    return f"{ms:.1f} ms" if ms < 10 else f"{ms:.0f} ms"


def _table(header: list[str], rows: list[list]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)


def _row(scene: dict, key: str) -> dict | None:
    return next((r for r in scene["rows"] if r["config"] == key), None)


def labels(results: dict) -> dict[str, str]:
    return {r["config"]: r["label"] for s in results["scenes"] for r in s["rows"]}


def _relative_columns(results: dict, key: str, base: str) -> list[str]:
    """Arithmetic means over the scenes of Perf, SAH and Build relative to configuration `base`, in %."""
    ratios = []
    for scene in results["scenes"]:
        r, b = _row(scene, key), _row(scene, base)
        if r and b:
            ratios.append((r["mrays"] / b["mrays"], r["sah"] / b["sah"], r["build_ms"] / b["build_ms"]))
    if not ratios:
        return ["–", "–", "–"]
    mean = np.mean(ratios, axis=0) * 100
    return [f"{mean[0]:.1f}", f"{mean[1]:.1f}", f"{mean[2]:.2f}"]


def paper_table(results: dict, keys: tuple[str, ...], base: str, title: str, split_header: bool) -> str:
    """One row per configuration; per scene Perf (Mrays/s, all threads), SAH, Build; then the means relative
    to `base` (Table 3: SweepSAH, Table 4: SBVH)."""
    scenes = results["scenes"]
    present = [k for k in keys if any(_row(s, k) for s in scenes)]
    if not present:
        return ""
    header = ["Builder"]
    for s in scenes:
        sbvh = _row(s, "sbvh")
        tag = f" (SBVH: {sbvh['split_references'] / s['triangles'] - 1:.0%} splits)" if split_header and sbvh else ""
        header += [f"{s['name']}{tag} Perf Mrays/s", "SAH", "Build"]
    name = labels(results).get(base, base)
    header += [f"Perf % of {name}", f"SAH % of {name}", f"Build % of {name}"]
    rows = []
    for key in present:
        row = [labels(results)[key]]
        for s in scenes:
            r = _row(s, key)
            row += [f"{r['mrays']:.2f}", f"{r['sah']:.2f}", format_ms(r["build_ms"])] if r else ["–"] * 3
        rows.append(row + _relative_columns(results, key, base))
    if results.get("embree"):
        row = ["Embree (reference)"]
        for s in scenes:
            e = s.get("embree")
            row += [f"({e['mrays_1_thread']:.2f}, 1 thread)", "–", format_ms(e["build_ms"])] if e else ["–"] * 3
        rows.append(row + ["–"] * 3)
    return f"{title}\n\n" + _table(header, rows)


def embree_table(results: dict) -> str:
    """Our trace with one thread against embreex's single-threaded run(), on the same rays."""
    rows = []
    for s in results["scenes"]:
        e = s.get("embree")
        if not e:
            continue
        for r in s["rows"]:
            rows.append([s["name"], r["label"], f"{r['mrays_1_thread']:.2f}", f"{r['mrays']:.2f}",
                         f"{e['mrays_1_thread']:.2f}", f"{r['mrays_1_thread'] / e['mrays_1_thread']:.2f}×",
                         format_ms(r["build_ms"]), format_ms(e["build_ms"])])
    if not rows:
        return ""
    return ("Per-thread ray throughput against Embree (embreex's run() is single-threaded; Embree's BVH is its "
            "own wide BVH with SIMD traversal, so this compares whole ray tracers, not builders):\n\n"
            + _table(["scene", "builder", "Mrays/s 1 thread", f"Mrays/s {results['threads']} threads",
                      "Embree Mrays/s 1 thread", "ratio per thread", "build", "Embree build"], rows))


def scene_candidates(scene: dict, keys=None) -> list[Candidate]:
    return [Candidate(r["config"], r["build_ms"] / 1e3, r["mrays"] * 1e6) for r in scene["rows"]
            if keys is None or r["config"] in keys]


def reference_rate(scene: dict) -> float:
    """SweepSAH's maximum achievable rate (Fig. 4's unit), or the best rate measured when SweepSAH was not."""
    sweep = _row(scene, "sweep_sah")
    return sweep["mrays"] * 1e6 if sweep else max(r["mrays"] for r in scene["rows"]) * 1e6


def average_curves(results: dict, keys=None) -> dict[str, np.ndarray]:
    """Fig. 4's curves averaged over the scenes: the mean of each configuration's relative effective rate, over
    the scenes that measured it."""
    sums: dict[str, list] = {}
    for scene in results["scenes"]:
        curves = relative_curves(scene_candidates(scene, keys), GRID, reference_rate(scene))
        for name, values in curves.items():
            sums.setdefault(name, []).append(values)
    return {name: np.mean(v, axis=0) for name, v in sums.items()}


def average_ranges(results: dict, keys=None) -> list[Range]:
    curves = average_curves(results, keys)
    return best_ranges_on_grid({n: list(v) for n, v in curves.items()}, GRID)


def crossover_section(results: dict) -> str:
    names = labels(results)
    label = lambda key: names.get(key, key)  # noqa: E731
    lines = []
    for scene in results["scenes"]:
        ranges = [Range(r["config"], r["k_from"], r["k_to"]) for r in scene["crossover"]["ranges"]]
        lines.append(f"- {scene['name']}: {describe_ranges(ranges, label)}")
    if len(results["scenes"]) > 1:
        lines.append(f"- average of the {len(results['scenes'])} scenes (mean relative effective rate, "
                     f"on a grid of 100 points per decade): {describe_ranges(average_ranges(results), label)}")
    no_split = [k for k in names if k in ("lbvh", "trbvh", "sweep_sah")]
    if 1 < len(no_split) < len(names):
        if len(results["scenes"]) > 1:
            ranges, what = average_ranges(results, no_split), "average"
        else:
            ranges = best_ranges(scene_candidates(results["scenes"][0], no_split), 1e4, 1e12)
            what = results["scenes"][0]["name"]
        lines.append(f"- {what}, builders without splitting only: {describe_ranges(ranges, label)}")
    where = (f"rates with {results['threads']} threads" if results["device"] == "cpu" else
             "rates on the GPU (kernel time), builds of SweepSAH and SBVH on the CPU")
    return ("Crossover (Fig. 4): the builder with the shortest frame, build + K / rate, for K rays per frame in "
            f"[1e4, 1e12], {where}.\n\n" + "\n".join(lines)
            + f"\n\n{PAPER_RANGES}")


def markdown(results: dict, png_name: str | None = None) -> str:
    settings = results["settings"]
    scenes = ", ".join(f"{s['name']} ({s['triangles']:,} triangles, {s['kind']}, {len(s['viewpoints'])} viewpoints)"
                       for s in results["scenes"])
    device = ("CPU" if results["device"] == "cpu" else
              "GPU (LBVH and TRBVH built on the GPU, SweepSAH and SBVH on the CPU; every BVH traced on the GPU, Perf "
              "from the kernel's time)")
    gpu = results.get("gpu")
    gpu_text = (f" GPU: {gpu.get('name', 'unknown')} (CUDA runtime {gpu.get('cuda_runtime_version')})." if gpu
                else "")
    intro = (f"## Crossover benchmark: build time, SAH and diffuse rays ({results['device']})\n\n"
             f"Machine: {results['machine']}.{gpu_text} Date: {results['date']}. Device: {device}; "
             f"{results['threads']} threads. Scenes: {scenes}. {settings['rays']:,} diffuse rays per scene "
             "(split evenly over the viewpoints: primary rays -> hits -> cosine-weighted bounces, the same rays "
             f"for every builder); Perf is the mean over viewpoints of the median of {_runs(settings['repeats'])} "
             f"after a warm-up. Build: median of up to {_runs(settings['repeats'], 'build')} after a warm-up "
             f"(fewer when a build takes long: {settings['build_budget_s']:.0f} s budget per configuration), the "
             "whole trbvh.build(). Relative columns: arithmetic means over the scenes.")
    parts = [intro,
             paper_table(results, TABLE3, "sweep_sah", "Without splitting (shape of Table 3):", False),
             paper_table(results, TABLE4, "sbvh", "With splitting (shape of Table 4):", True),
             embree_table(results), crossover_section(results)]
    if png_name:
        parts.append(f"Fig. 4: ![effective ray throughput against rays per frame]({png_name}) (effective rate "
                     "relative to SweepSAH's maximum, the Pareto frontier, the best ranges).")
    return "\n\n".join(p for p in parts if p) + "\n"


def summary_lines(results: dict) -> list[str]:
    """Short console lines: the best ranges of K per scene."""
    names = labels(results)
    out = []
    for scene in results["scenes"]:
        ranges = [Range(r["config"], r["k_from"], r["k_to"]) for r in scene["crossover"]["ranges"]]
        out.append(f"{scene['name']}: {describe_ranges(ranges, lambda k: names.get(k, k))}")
    return out
