"""Ray queries on the GPU (cuda/device_trace.hpp, kernels after Aila & Laine 2009) behind Bvh.intersect/occluded.

Where a query runs: ``device=None`` traces on the GPU when the Bvh lives there (built with device="cuda") or the
rays are GPU arrays, else on the CPU; ``device="cuda"`` or ``"cpu"`` says so explicitly. A Bvh built on the CPU
(any builder) is uploaded at its first GPU query and kept on the GPU beside the host copy; a device-built Bvh is
traced where it lies. GPU rays (``__cuda_array_interface__``: CuPy, PyTorch, Numba; or a CUDA ``__dlpack__``) are
read in place, without a copy: float32, rows of 3 (or 6) contiguous floats with any row stride; tmin/tmax scalars
or (N,) float32 GPU arrays. Their hits come back as arrays of the same library (PyTorch for PyTorch rays, else
CuPy), on the same GPU. Numpy rays are uploaded and their hits copied back as numpy arrays. Hits are exactly the
CPU traversal's (same triangle test, same order of visits).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import _core, _cuda
from .hits import Hits, ray_arrays

DEVICES = ("cpu", "cuda")
_KDL_CUDA, _KDL_CUDA_MANAGED = 2, 13
_DLPACK_TYPESTR = {(0, 32): "<i4", (1, 32): "<u4", (2, 32): "<f4", (2, 64): "<f8", (2, 16): "<f2"}


@dataclass(frozen=True)
class _View:
    """An array in device memory: address, shape, strides in items, dtype string, producer stream, owner."""

    address: int
    shape: tuple
    strides: tuple
    typestr: str
    stream: int
    owner: object


def bvh_on_gpu(native) -> bool:
    return _cuda.compiled() and isinstance(native, _core.DeviceBvh)


def _contiguous_strides(shape) -> tuple:
    strides, step = [], 1
    for n in reversed(shape):
        strides.append(step)
        step *= int(n)
    return tuple(reversed(strides))


def _device_view(name: str, a) -> _View | None:
    """The device array behind `a`, or None when `a` is not a GPU array."""
    if a is None or isinstance(a, (np.ndarray, np.generic, int, float, list, tuple)):
        return None
    cai = _cuda._interface(a)
    if cai is not None:
        shape, typestr = tuple(int(n) for n in cai["shape"]), cai["typestr"]
        if cai.get("mask") is not None:
            raise ValueError(f"{name}: masked device arrays are not supported")
        itemsize = int(typestr[2:]) if typestr[2:].isdigit() else 1
        strides = cai.get("strides")
        if strides is None:
            strides = _contiguous_strides(shape)
        else:
            if any(s % itemsize for s in strides):
                raise ValueError(f"{name}: strides {tuple(strides)} are not whole items")
            strides = tuple(int(s) // itemsize for s in strides)
        stream = cai["stream"] if "stream" in cai else 1
        return _View(int(cai["data"][0]), shape, strides, typestr, int(stream or 0), a)
    device = _cuda._dlpack_device(a)
    if device is not None and device[0] in (_KDL_CUDA, _KDL_CUDA_MANAGED):
        try:
            capsule = a.__dlpack__(stream=_core.cuda_stream())
        except (RuntimeError, BufferError) as error:  # e.g. a PyTorch tensor that requires grad
            raise TypeError(f"{name}: the GPU array cannot be shared without a copy: {error}") from error
        address, _, _, shape, strides, code, bits, lanes = _core.dlpack_view(capsule)
        typestr = _DLPACK_TYPESTR.get((code, bits), f"dlpack(code={code}, bits={bits})") if lanes == 1 else "vector"
        shape = tuple(int(n) for n in shape)
        strides = _contiguous_strides(shape) if strides is None else tuple(int(s) for s in strides)
        return _View(int(address), shape, strides, typestr, 0, (a, capsule))
    return None


def _is_device_array(a) -> bool:
    """Whether `a` is a GPU array, asked without exporting it (the export, and its errors, come with the query)."""
    if a is None or isinstance(a, (np.ndarray, np.generic, int, float, list, tuple)):
        return False
    if _cuda._interface(a) is not None:
        return True
    device = _cuda._dlpack_device(a)
    return device is not None and device[0] in (_KDL_CUDA, _KDL_CUDA_MANAGED)


def resolve_device(device, native, origins, directions, tmin, tmax) -> str:
    """'cuda' or 'cpu' for a query (see the module's docstring); raises for what cannot run where asked."""
    if device is not None and (not isinstance(device, str) or device not in DEVICES):
        raise ValueError(f"device: unknown device {device!r} (available: None, {', '.join(map(repr, DEVICES))})")
    on_gpu = bvh_on_gpu(native)
    gpu_rays = any(_is_device_array(a) for a in (origins, directions, tmin, tmax))
    if device is None:
        return "cuda" if on_gpu or gpu_rays else "cpu"
    if device == "cpu":
        if on_gpu:
            raise ValueError("device='cpu': this Bvh was built with device='cuda' and lives on the GPU; trace it "
                             "there (device=None or 'cuda'), or build it with device='cpu'")
        if gpu_rays:
            raise TypeError("device='cpu': the rays are GPU arrays; pass numpy arrays, or trace on the GPU")
    return device


def trace_of(bvh):
    """The GPU trace copy of a Bvh: a device build's own, or a CPU build's uploaded once and kept."""
    _cuda.require()
    native = bvh._native
    if bvh_on_gpu(native):
        return native.trace
    trace = getattr(bvh, "_gpu_trace", None)
    if trace is None:
        trace = _core.gpu_upload_trace(native)
        bvh._gpu_trace = trace
    return trace


def _rows(name: str, view: _View, columns: int, shape_text: str) -> int:
    """Checks a float32 (N, columns) GPU array with contiguous rows; returns its row stride in floats."""
    if view.typestr != "<f4":
        raise TypeError(f"{name}: a GPU array must have dtype float32, got {view.typestr} (convert it on the "
                        f"device first, e.g. with astype)")
    if len(view.shape) != 2 or view.shape[1] != columns:
        raise ValueError(f"{name}: expected shape {shape_text}, got {view.shape}")
    if view.strides[1] != 1:
        raise ValueError(f"{name}: the {columns} floats of a row must be contiguous (strides {view.strides} items)")
    if view.shape[0] <= 1:
        return 0
    if view.strides[0] < 0:
        raise ValueError(f"{name}: negative row strides are not supported")
    return int(view.strides[0])


def _interval_end(name: str, value, n: int, default: float):
    """(address, stride, value): a GPU (N,) float32 array by address, or a scalar as the value."""
    view = _device_view(name, value)
    if view is not None:
        if view.typestr != "<f4":
            raise TypeError(f"{name}: a GPU array must have dtype float32, got {view.typestr}")
        if view.shape not in ((n,), ()):
            raise ValueError(f"{name}: expected a scalar or shape ({n},), got {view.shape}")
        per_ray = view.shape == (n,) and n > 1  # a 0-d array is one value for every ray: stride 0
        if per_ray and view.strides[0] < 0:
            raise ValueError(f"{name}: negative strides are not supported")
        return view.address, (int(view.strides[0]) if per_ray else 0), default, view
    a = np.asarray(value)
    if a.ndim != 0:
        raise TypeError(f"{name}: with rays on the GPU, pass a scalar or a GPU array of shape ({n},), not a host array")
    if a.dtype.kind not in "fiu" or a.dtype == np.bool_:
        raise TypeError(f"{name}: expected a number or an array of numbers, got dtype {a.dtype}")
    with np.errstate(over="ignore"):
        return 0, 0, float(np.float32(a)), None


def _allocator(owner):
    """empty(n, dtype) in the array library of `owner` (PyTorch for a tensor, else CuPy) and its arrays' address
    and allocation stream."""
    target = owner[0] if isinstance(owner, tuple) else owner
    if type(target).__module__.split(".")[0] == "torch":
        import torch

        dtypes = {np.float32: torch.float32, np.int32: torch.int32, np.bool_: torch.bool}
        stream = torch.cuda.current_stream(target.device).cuda_stream
        return (lambda n, dt: torch.empty(n, dtype=dtypes[dt], device=target.device)), \
            (lambda a: a.data_ptr()), stream or 1
    try:
        import cupy
    except ImportError:
        raise TypeError("GPU rays other than PyTorch tensors need CuPy for the hits they return") from None
    stream = cupy.cuda.get_current_stream().ptr
    return (lambda n, dt: cupy.empty(n, dtype=dt)), (lambda a: a.data.ptr), stream or 1


def _device_query(origins, directions, tmin, tmax):
    """The GPU rays of a query as the native calls take them, the allocator of the hits, and the streams to wait for."""
    if directions is None:
        rays = _device_view("rays", origins)
        if rays is None:
            raise TypeError("rays: expected a GPU array")
        stride = _rows("rays", rays, 6, "(N, 6) when directions is None")
        o_addr, d_addr, d_stride, n = rays.address, rays.address + 12, stride, rays.shape[0]
        o_stride, views = stride, [rays]
    else:
        o, d = _device_view("origins", origins), _device_view("directions", directions)
        if o is None or d is None:
            raise TypeError("origins, directions: pass both on the GPU or both on the host, not one of each")
        o_stride, d_stride = _rows("origins", o, 3, "(N, 3)"), _rows("directions", d, 3, "(N, 3)")
        if d.shape[0] != o.shape[0]:
            raise ValueError(f"directions: {d.shape[0]} rows, but origins has {o.shape[0]}")
        o_addr, d_addr, n, views = o.address, d.address, o.shape[0], [o, d]
    lo = _interval_end("tmin", tmin, n, 0.0)
    hi = _interval_end("tmax", tmax, n, float("inf"))
    views += [v for v in (lo[3], hi[3]) if v is not None]
    empty, address, out_stream = _allocator(views[0].owner)
    streams = {v.stream for v in views} | {out_stream}
    args = (o_addr, o_stride, d_addr, d_stride, n, lo[0], lo[1], lo[2], hi[0], hi[1], hi[2])
    return args, n, empty, address, streams - {0}, views


def _host_rays(origins, directions, tmin, tmax):
    o, d, lo, hi = ray_arrays(origins, directions, tmin, tmax)
    n = o.shape[0]

    def end(a, default):
        if n == 0:
            return default
        return float(a[0]) if a.strides == (0,) else np.ascontiguousarray(a)

    return np.ascontiguousarray(o), np.ascontiguousarray(d), end(lo, 0.0), end(hi, float("inf"))


def intersect(bvh, origins, directions, tmin, tmax, count_steps: bool):
    """Closest hits on the GPU: (Hits, the kernel's GPU time in ms)."""
    trace = trace_of(bvh)
    if not any(_is_device_array(a) for a in (origins, directions, tmin, tmax)):
        hits, ms = _core.gpu_intersect_host(trace, *_host_rays(origins, directions, tmin, tmax), bool(count_steps))
        return Hits(*hits), ms
    args, n, empty, address, streams, _views = _device_query(origins, directions, tmin, tmax)
    t, prim, u, v = empty(n, np.float32), empty(n, np.int32), empty(n, np.float32), empty(n, np.float32)
    steps = empty(n, np.int32) if count_steps else None
    for stream in streams:
        _core.cuda_wait_for_stream(stream)
    ms = _core.gpu_intersect(trace, *args, address(t), address(prim), address(u), address(v),
                             address(steps) if steps is not None else 0)
    return Hits(t, prim, u, v, steps), ms


def occluded(bvh, origins, directions, tmin, tmax):
    """Any hit on the GPU: (bool array, the kernel's GPU time in ms)."""
    trace = trace_of(bvh)
    if not any(_is_device_array(a) for a in (origins, directions, tmin, tmax)):
        return _core.gpu_occluded_host(trace, *_host_rays(origins, directions, tmin, tmax))
    args, n, empty, address, streams, _views = _device_query(origins, directions, tmin, tmax)
    out = empty(n, np.bool_)
    for stream in streams:
        _core.cuda_wait_for_stream(stream)
    return out, _core.gpu_occluded(trace, *args, address(out))
