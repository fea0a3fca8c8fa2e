"""The `trbvh` console script: demo, info, calibrate, and its handling of bad arguments."""

import subprocess
import sys

import pytest

from conftest import SCENES_DIR, load_scene
from trbvh.cli import main


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "trbvh.cli", *args], capture_output=True, text=True, timeout=600)


def words(text: str) -> str:
    return " ".join(text.split())  # rich wraps lines at 80 columns without a terminal


def test_demo_prints_a_table_with_every_builder_and_ends_with_the_crossover():
    import trbvh

    r = run_cli("demo", "--triangles", "20000", "--rays", "4000")
    assert r.returncode == 0, r.stderr
    for builder in trbvh.BUILDERS:
        assert builder in r.stdout
    assert "Mtris/s" in r.stdout and "SAH" in r.stdout and "Mrays/s" in r.stdout
    last = words(r.stdout).split("Crossover (paper Fig. 4)")[-1]
    assert any(label in last for label in ("LBVH", "TRBVH", "SweepSAH", "SBVH"))
    assert "LBVH below 7M rays per frame, TRBVH 7M–25G, SweepSAH beyond" in last


def test_info_prints_the_stats_of_a_mesh():
    load_scene("bunny")
    r = run_cli("info", str(SCENES_DIR / "bunny.obj"))
    assert r.returncode == 0, r.stderr
    assert "69,451 triangles" in words(r.stdout) and "SAH cost" in r.stdout  # the title wraps to the table's width


def test_info_of_a_missing_file_fails_cleanly():
    r = run_cli("info", "no/such/file.obj")
    assert r.returncode == 2 and "no such file" in r.stderr


def test_calibrate_show_prints_what_auto_uses(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("TRBVH_CACHE_DIR", str(tmp_path))
    assert main(["calibrate", "--show"]) == 0
    out = words(capsys.readouterr().out)
    assert "built-in defaults" in out and "SweepSAH" in out and "on this scene:" in out


def test_calibrate_measures_and_caches(tmp_path, monkeypatch, capsys):
    monkeypatch.setenv("TRBVH_CACHE_DIR", str(tmp_path))
    assert main(["calibrate", "--triangles", "2000", "--rays", "2000"]) == 0
    assert "calibration just measured" in words(capsys.readouterr().out)
    assert len(list(tmp_path.glob("calibration-cpu-*.json"))) == 1
    assert main(["calibrate", "--show"]) == 0
    assert "calibration cached in" in words(capsys.readouterr().out)


@pytest.mark.parametrize("args, message", [
    (["demo", "--triangles", "10"], "triangles: must be >= 100"),
    (["demo", "--triangles", "2000", "--rays", "5"], "rays: need at least 1000"),
    (["calibrate", "--rays", "5"], "rays: need at least 1000"),
    (["calibrate", "--triangles", "5"], "triangles: must be >= 100"),
])
def test_bad_values_fail_cleanly(args, message, capsys):
    assert main(args) == 2
    assert message in capsys.readouterr().err


@pytest.mark.parametrize("args", [[], ["nope"], ["info"], ["info", "x.obj", "--builder", "bvh"],
                                  ["demo", "--triangles", "many"], ["render", "demo"]])
def test_bad_command_lines_exit_with_usage(args, capsys):
    with pytest.raises(SystemExit) as exc:
        main(args)
    assert exc.value.code == 2 and "usage: trbvh" in capsys.readouterr().err
