"""The figure of `trbvh bench`, after the paper's Fig. 4: effective ray throughput K / (build + K / rate) against
rays per frame K, relative to SweepSAH's maximum achievable rate; solid lines for builders without splitting,
dashed with splitting (as in the paper), the Pareto frontier, and a bar of the ranges of K where each is best."""

from __future__ import annotations

import math

import numpy as np

from .benchmark_report import GRID, average_curves, average_ranges, labels, reference_rate, scene_candidates
from .crossover import Candidate, Range, format_k, relative_curves

COLORS = {"lbvh": "tab:orange", "trbvh": "tab:blue", "trbvh_split": "tab:blue", "sweep_sah": "tab:red",
          "sbvh": "tab:green", "embree": "0.5"}
SPLITTING = {"trbvh_split", "sbvh"}


def _panel(ax, title: str, curves: dict, ranges: list[Range], names: dict, reference=None) -> None:
    for key, values in curves.items():
        ax.plot(GRID, values, color=COLORS.get(key, "k"), linestyle="--" if key in SPLITTING else "-",
                linewidth=1.6, label=names.get(key, key))
    if reference is not None:
        ax.plot(GRID, reference, color=COLORS["embree"], linestyle=":", linewidth=1.4,
                label="Embree (reference, 1-thread trace)")
    frontier = np.max(np.stack(list(curves.values())), axis=0)
    ax.plot(GRID, frontier, color="k", linewidth=6, alpha=0.15, solid_capstyle="butt", label="Pareto frontier")
    # Scaled to the builders; Embree's curve, when higher, runs off the top with its plateau written there.
    top = max(1.05, float(np.max(frontier)) * 1.15)
    if reference is not None and float(np.max(reference)) > top:
        ax.text(GRID[-1], top * 0.985, f"Embree plateau {float(np.max(reference)):.2f} ↑", ha="right", va="top",
                fontsize=7, color=COLORS["embree"])
    for r in ranges:
        ax.axvspan(r.k_from, r.k_to, ymin=0.0, ymax=0.035, color=COLORS.get(r.name, "k"),
                   alpha=0.9 if r.name not in SPLITTING else 0.5)
        if r.k_from > GRID[0]:
            ax.axvline(r.k_from, color="k", linestyle=":", linewidth=0.8)
            ax.text(r.k_from, top * 0.97, format_k(r.k_from), rotation=90, va="top", ha="right", fontsize=7)
    ax.set_xscale("log")
    ax.set_xlim(GRID[0], GRID[-1])
    ax.set_ylim(0, top)
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("rays per frame K")
    ax.set_ylabel("effective rate / SweepSAH max")
    ax.grid(True, which="major", alpha=0.3)


def _embree_curve(scene: dict) -> np.ndarray | None:
    e = scene.get("embree")
    if not e:
        return None
    c = Candidate("embree", e["build_ms"] / 1e3, e["mrays_1_thread"] * 1e6)
    return np.array(relative_curves([c], GRID, reference_rate(scene))["embree"])


def plot_crossover(results: dict, path) -> None:
    """Writes the figure: one panel per scene, and first the average over the scenes when there are several."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = labels(results)
    scenes = results["scenes"]
    panels = []
    if len(scenes) > 1:
        embree = [_embree_curve(s) for s in scenes]
        reference = np.mean(embree, axis=0) if all(e is not None for e in embree) else None
        average = {k: np.asarray(v) for k, v in average_curves(results).items()}
        panels.append((f"average of {len(scenes)} scenes", average, average_ranges(results), reference))
    for s in scenes:
        curves = {k: np.asarray(v) for k, v in
                  relative_curves(scene_candidates(s), GRID, reference_rate(s)).items()}
        ranges = [Range(r["config"], r["k_from"], r["k_to"]) for r in s["crossover"]["ranges"]]
        panels.append((f"{s['name']} ({s['triangles']:,} triangles)", curves, ranges, _embree_curve(s)))
    cols = min(3, len(panels))
    rows = math.ceil(len(panels) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(5.2 * cols, 3.9 * rows), squeeze=False)
    for ax, (title, curves, ranges, reference) in zip(axes.flat, panels):
        _panel(ax, title, curves, ranges, names, reference)
    for ax in list(axes.flat)[len(panels):]:
        ax.axis("off")
    handles, legend_labels = axes.flat[0].get_legend_handles_labels()
    gpu = results.get("gpu", {}).get("name", "")
    device = "CPU" if results["device"] == "cpu" else f"GPU {gpu}, SweepSAH and SBVH built on the CPU"
    fig.suptitle(f"Effective ray throughput K / (build + K / rate) relative to SweepSAH's maximum ({device}; "
                 f"{results['machine']}, {results['threads']} threads)", fontsize=10)
    fig.legend(handles, legend_labels, loc="lower center", ncol=min(8, len(handles)), fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.06, 1, 0.95))
    fig.savefig(path, dpi=110)
    plt.close(fig)
