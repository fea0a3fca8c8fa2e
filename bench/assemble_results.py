"""Assembles bench/RESULTS.md from the reports the benchmarks write to bench/out/*.md, in pipeline order."""

from __future__ import annotations

from pathlib import Path

HERE = Path(__file__).resolve().parent
ORDER = ["lbvh", "treelet", "treelet_params", "reference", "presplit", "trace", "robustness", "crossover", "cuda",
         "gpu_trace", "crossover_cuda"]
GPU_REPORTS = ("cuda", "gpu_trace", "crossover_cuda")
HEADER = """# Benchmark results

Every table below was produced by the script in bench/ named in its section, on the machine it names.
Times are medians over several runs after a warm-up. SAH costs are Eq. 1 of the paper (Ci = 1.2, Cl = 0,
Ct = 1) over the final tree. Re-run a script to refresh its section, then `python bench/assemble_results.py`.

The CPU tables come from a virtual machine of 2 cores whose speed drifts with its host's load: the same build's
median has moved by up to 2x between runs minutes apart. Within one table the runs take turns, so compare the
ratios a table gives rather than absolute times across tables.

Memory the process touches for the first time is slow on this machine: the kernel zeroes each fresh page on its
first touch, and a profile of dragon builds with 30% pre-splits once spent 55% of their time there. Builds now
keep released large blocks mapped for the next build (up to 1 GiB; trbvh.host_memory()), so after the warm-up
build the medians below run in memory that is already mapped; a process's first build still pays for it (dragon's
LBVH at 2 threads: 94–122 ms for a process's first build, 37–38 ms for the next ones; 59 ms with the cache off).
"""
NO_GPU = """## GPU

No GPU results yet: bench/bench_cuda.py, bench/bench_gpu_trace.py and the GPU crossover
(`python bench/bench_crossover.py --device cuda`) have not been run on a GPU machine.
"""


def main() -> None:
    reports = {p.stem: p for p in (HERE / "out").glob("*.md")}
    names = [n for n in ORDER if n in reports] + sorted(set(reports) - set(ORDER))
    parts = [HEADER] + [reports[n].read_text().strip() + "\n" for n in names]
    if not any(n in reports for n in GPU_REPORTS):
        parts.append(NO_GPU)
    (HERE / "RESULTS.md").write_text("\n".join(parts))
    print(f"bench/RESULTS.md: {', '.join(names)}")


if __name__ == "__main__":
    main()
