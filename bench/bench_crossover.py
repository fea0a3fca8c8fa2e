"""The crossover benchmark (paper Tables 3 and 4, Fig. 4) on the shared scenes and the demo scene, through
`trbvh bench` (python/trbvh/benchmark.py).

Full CPU run (5 scenes: bunny, sponza, sibenik, dragon, the 1M-triangle demo; 5 configurations and Embree;
500,000 diffuse rays per scene, medians of 3 runs), about 7 minutes on the 2-core development machine while other
work shares it (5.7 minutes measured with 300,000 rays), less on a quiet one; SBVH's builds on dragon and the demo
take most of it:

    python bench/bench_crossover.py

GPU run (lbvh/trbvh built on the GPU, SweepSAH and SBVH on the CPU as in the paper):

    python bench/bench_crossover.py --device cuda

Writes bench/crossover/crossover[_cuda].json (every number), bench/crossover/crossover[_cuda].md and
bench/crossover/crossover_{cpu,cuda}.png (Fig. 4; committed), and the Markdown again to
bench/out/crossover[_cuda].md for bench/assemble_results.py. Extra arguments go to `trbvh bench` (e.g. --quick).
"""

from __future__ import annotations

import sys

from common import OUT_DIR, ROOT, SCENE_FILES, SCENES_DIR

from trbvh.cli import main as trbvh_main

CROSSOVER_DIR = ROOT / "bench" / "crossover"
RAYS = 500_000


def main(argv: list[str]) -> int:
    device = "cuda" if "cuda" in argv else "cpu"
    name = "crossover" if device == "cpu" else "crossover_cuda"
    scenes = [str(SCENES_DIR / f) for f in SCENE_FILES.values() if (SCENES_DIR / f).is_file()] + ["demo"]
    rc = trbvh_main(["bench", *scenes, "--rays", str(RAYS), "--out", str(CROSSOVER_DIR), "--name", name, *argv])
    if rc == 0:
        # RESULTS.md lives in bench/, beside the crossover/ folder of the PNG.
        text = (CROSSOVER_DIR / f"{name}.md").read_text()
        png = f"crossover_{device}.png"
        OUT_DIR.mkdir(parents=True, exist_ok=True)
        (OUT_DIR / f"{name}.md").write_text(text.replace(f"]({png})", f"](crossover/{png})"))
        print(f"bench/out/{name}.md")
    return rc


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
