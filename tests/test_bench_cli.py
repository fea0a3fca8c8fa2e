"""`trbvh bench`: the quick run on a small scene writes a JSON of every number, the Markdown tables (Tables 3 and 4,
the crossover ranges) and the Fig. 4 PNG; bad arguments fail cleanly."""

import json
import math
import re
import subprocess
import sys

import numpy as np
import pytest

from trbvh.benchmark import CONFIGS, embree_available
from trbvh.cli import main


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    r = subprocess.run([sys.executable, "-m", "trbvh.cli", "bench", "--quick", "demo", "--demo-triangles", "20000",
                        "--rays", "4000", "--out", str(out)], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    return out, r.stdout


def positive(x) -> bool:
    return isinstance(x, (int, float)) and math.isfinite(x) and x > 0


def test_quick_bench_writes_json_of_every_number(quick_run):
    out, _ = quick_run
    data = json.loads((out / "crossover.json").read_text())
    assert data["device"] == "cpu" and data["threads"] >= 1 and "cores" in data["machine"]
    (scene,) = data["scenes"]
    assert scene["name"] == "demo" and scene["triangles"] == 20000 and len(scene["viewpoints"]) == 2
    assert sum(scene["rays_per_view"]) == 4000
    assert [r["config"] for r in scene["rows"]] == list(CONFIGS)
    for row in scene["rows"]:
        for key in ("build_ms", "sah", "mrays", "mrays_1_thread"):
            assert positive(row[key]), (row["config"], key, row[key])
        assert row["build_ms"] == np.median(row["build_ms_runs"])
        assert len(row["mrays_per_view"]) == 2 and row["mrays"] == pytest.approx(np.mean(row["mrays_per_view"]))
        assert row["references"] >= row["triangles"] == 20000
    split = next(r for r in scene["rows"] if r["config"] == "trbvh_split")
    assert split["split_references"] > split["triangles"]
    ranges = scene["crossover"]["ranges"]
    assert ranges[0]["k_from"] == 1e4 and ranges[-1]["k_to"] == 1e12
    assert all(a["k_to"] == b["k_from"] for a, b in zip(ranges, ranges[1:]))
    if embree_available():
        e = scene["embree"]
        assert positive(e["build_ms"]) and positive(e["mrays_1_thread"]) and "embreex" in e["builder"]


def test_quick_bench_writes_markdown_tables_with_numbers(quick_run):
    out, stdout = quick_run
    md = (out / "crossover.md").read_text()
    assert "shape of Table 3" in md and "shape of Table 4" in md and "Crossover (Fig. 4)" in md
    assert "2 cores" in md or "cores" in md
    table3 = md.split("shape of Table 3")[1].split("shape of Table 4")[0]
    rows = [line for line in table3.splitlines() if line.startswith("| ")]
    assert rows[0].startswith("| Builder") and "% of SweepSAH" in rows[0]
    sweep = next(line for line in rows if line.startswith("| SweepSAH"))
    assert "| 100.0 | 100.0 | 100.00 |" in sweep
    for label in ("TRBVH", "LBVH"):
        line = next(line for line in rows if line.startswith(f"| {label} |"))
        numbers = [float(x) for x in re.findall(r"\| ([0-9]+\.[0-9]+)(?= \|)", line)]
        assert len(numbers) >= 5 and all(n > 0 for n in numbers)
    assert "% of SBVH" in md and "SBVH:" in md
    assert re.search(r"- demo: (LBVH|TRBVH|SweepSAH|SBVH|TRBVH \(30% splits\))", md)
    assert "LBVH below 7M" in md  # the paper's ranges beside ours
    assert "best builder by rays per frame, demo:" in " ".join(stdout.split())


def test_quick_bench_writes_the_fig4_png(quick_run):
    import matplotlib.image

    out, _ = quick_run
    image = matplotlib.image.imread(out / "crossover_cpu.png")
    assert image.ndim == 3 and image.shape[0] > 200 and image.shape[1] > 300
    assert image[..., :3].std() > 0.05  # curves and text, not a blank canvas
    assert len(np.unique(image[..., :3].reshape(-1, 3), axis=0)) > 50


@pytest.mark.parametrize("args, message", [
    (["--builders", "nope"], "unknown 'nope'"),
    (["--builders", "lbvh,bvh2"], "unknown 'bvh2'"),
    (["--rays", "10"], "at least 1000"),
    (["--repeats", "0"], "repeats"),
    (["--views", "0"], "views"),
    (["--demo-triangles", "5"], "triangles"),
    (["no/such/scene.obj"], "no such file"),
])
def test_bench_refuses_bad_arguments(tmp_path, capsys, args, message):
    assert main(["bench", "--quick", "--out", str(tmp_path / "out"), *args]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_bench_on_cuda_without_a_gpu_fails_cleanly(tmp_path, capsys):
    import trbvh

    if trbvh.cuda_available():
        pytest.skip("a CUDA device is present")
    assert main(["bench", "--quick", "--device", "cuda", "--out", str(tmp_path)]) == 2
    assert "cuda" in capsys.readouterr().err.lower()


def test_bench_argument_errors_exit_like_argparse(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["bench", "--device", "tpu"])
    assert exc.value.code == 2 and "invalid choice" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["bench", "--rays", "many"])
