"""The treelet headers of trbvh/core compile with nvcc against a warp of real intrinsics (__shfl_sync,
__ballot_sync, __syncwarp): the code shared by the CPU emulation and the CUDA backend stays device code."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.mark.skipif(shutil.which("nvcc") is None, reason="nvcc not found")
def test_treelet_code_compiles_for_sm90_with_a_hardware_warp(tmp_path):
    cmd = ["nvcc", "-arch=sm_90", "-x", "cu", "-std=c++17", "-fmad=false", "-I", str(ROOT / "cpp" / "include"),
           "-c", str(ROOT / "tests" / "cuda" / "treelet_warp_check.cu"), "-o", str(tmp_path / "check.o")]
    result = subprocess.run(cmd, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert "warning" not in result.stderr.lower(), result.stderr
