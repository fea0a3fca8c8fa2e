"""The `trbvh` console script."""

import subprocess
import sys

from conftest import SCENES_DIR, load_scene


def run_cli(*args):
    return subprocess.run([sys.executable, "-m", "trbvh.cli", *args], capture_output=True, text=True, timeout=600)


def test_demo_prints_a_table_with_every_builder():
    import trbvh

    r = run_cli("demo", "--triangles", "20000")
    assert r.returncode == 0, r.stderr
    for builder in trbvh.BUILDERS:
        assert builder in r.stdout
    assert "Mtris/s" in r.stdout and "SAH" in r.stdout


def test_info_prints_the_stats_of_a_mesh():
    load_scene("bunny")
    r = run_cli("info", str(SCENES_DIR / "bunny.obj"))
    assert r.returncode == 0, r.stderr
    assert "69,451 triangles" in r.stdout and "SAH cost" in r.stdout


def test_info_of_a_missing_file_fails_cleanly():
    r = run_cli("info", "no/such/file.obj")
    assert r.returncode == 2 and "no such file" in r.stderr
