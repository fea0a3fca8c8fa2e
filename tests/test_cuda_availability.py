"""trbvh.cuda_available() and trbvh.build_info() describe the build; without a usable GPU device="cuda" raises
a RuntimeError that says why (these run everywhere, CI included)."""

from __future__ import annotations

import numpy as np
import pytest

import trbvh


def test_build_info_reports_the_configuration():
    info = trbvh.build_info()
    assert {"version", "cxx_compiler", "openmp", "cuda_compiled", "cuda_devices"} <= set(info)
    assert isinstance(info["cuda_compiled"], bool) and isinstance(info["openmp"], bool)
    if info["cuda_compiled"]:
        assert info["cuda_architectures"] and info["cuda_compiler_version"] and info["cuda_runtime_version"] > 0


def test_cuda_available_means_compiled_and_a_device_visible():
    info = trbvh.build_info()
    assert trbvh.cuda_available() == (info["cuda_compiled"] and info["cuda_devices"] > 0)
    if info["cuda_devices"] == 0:  # and then it says why
        assert info["cuda_device_error"]
    else:
        assert "cuda_device_error" not in info


@pytest.mark.skipif(trbvh.cuda_available(), reason="a CUDA device is visible here")
def test_device_cuda_without_a_usable_gpu_raises_a_clear_error():
    v = np.random.default_rng(0).random((30, 3), dtype=np.float32)
    f = np.arange(30, dtype=np.int32).reshape(-1, 3)
    expected = "built without its CUDA backend" if not trbvh.build_info()["cuda_compiled"] else "no CUDA device"
    with pytest.raises(RuntimeError, match=expected):
        trbvh.build(v, f, device="cuda")


def test_unknown_devices_are_refused_by_name():
    with pytest.raises(ValueError, match="device: unknown device 'tpu'"):
        trbvh.build(np.zeros((3, 3), np.float32), np.zeros((1, 3), np.int32), device="tpu")
