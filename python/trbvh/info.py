"""What this trbvh was built with and what this machine offers: trbvh.build_info(), trbvh.cuda_available()."""

from __future__ import annotations

from . import _core, _cuda


def cuda_available() -> bool:
    """True when the CUDA backend is compiled in and a CUDA device is visible (device="cuda" can run)."""
    return _cuda.available()


def build_info() -> dict:
    """The build's configuration: version, C++ compiler, OpenMP (on, version, threads), and for CUDA
    ``cuda_compiled``, the architectures, the nvcc and runtime versions, how many devices are visible and, when
    none is, why (``cuda_device_error``, the CUDA runtime's word for it)."""
    info = dict(_core.build_info())
    info["cuda_devices"] = int(_core.cuda_device_count())
    if info["cuda_devices"] == 0:
        info["cuda_device_error"] = _core.cuda_device_error()
    return info
