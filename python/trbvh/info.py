"""What this trbvh was built with and what this machine offers: trbvh.build_info(), trbvh.cuda_available()."""

from __future__ import annotations

from . import _core, _cuda


def cuda_available() -> bool:
    """True when the CUDA backend is compiled in and a CUDA device is visible (device="cuda" can run)."""
    return _cuda.available()


def build_info() -> dict:
    """The build's configuration: version, C++ compiler, OpenMP (on, version, threads), and for CUDA
    ``cuda_compiled``, the architectures, the nvcc and runtime versions, and how many devices are visible."""
    info = dict(_core.build_info())
    info["cuda_devices"] = int(_core.cuda_device_count())
    return info
