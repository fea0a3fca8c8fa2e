"""device="cuda": the whole build on the GPU (cuda/ in the sources), with the CPU's arrays bit for bit.

Inputs already on the GPU are read in place: anything exposing ``__cuda_array_interface__`` (CuPy, PyTorch,
Numba, JAX) or a CUDA ``__dlpack__``; they must be C-contiguous float32 (V, 3) vertices and int32/uint32
(F, 3) faces. Host arrays (numpy, lists) are checked and converted as for the CPU and uploaded once.
"""

from __future__ import annotations

from dataclasses import dataclass

from . import _core, _validate

_KDL_CUDA, _KDL_CUDA_MANAGED = 2, 13
_DLPACK_TYPESTR = {(0, 32): "<i4", (1, 32): "<u4", (2, 32): "<f4"}


def compiled() -> bool:
    """Whether this trbvh was built with its CUDA backend."""
    return hasattr(_core, "build_cuda_device")


def available() -> bool:
    """CUDA backend compiled in and at least one CUDA device visible."""
    return compiled() and _core.cuda_device_count() > 0


def require() -> None:
    """Raises RuntimeError saying why device="cuda" cannot run here."""
    if not compiled():
        raise RuntimeError("device='cuda': this trbvh was built without its CUDA backend (no CUDA compiler was "
                           "found at build time, or TRBVH_CUDA=OFF); reinstall with the CUDA toolkit on PATH")
    if _core.cuda_device_count() == 0:
        raise RuntimeError("device='cuda': no CUDA device is visible (no GPU, no driver, or CUDA_VISIBLE_DEVICES "
                           f"hides it; the CUDA runtime says: {_core.cuda_device_error()})")


@dataclass(frozen=True)
class DeviceArray:
    """A C-contiguous (rows, 3) array in device memory, by address, with what keeps it alive."""

    address: int
    rows: int
    typestr: str
    stream: int
    owner: object


def _interface(a):
    try:
        return a.__cuda_array_interface__
    except Exception:  # CPU tensors raise instead of lacking the attribute
        return None


def _dlpack_device(a):
    try:
        return tuple(a.__dlpack_device__())
    except Exception:
        return None


def _check(name: str, what: str, shape, typestr: str, contiguous: bool, dtypes: tuple[str, ...]) -> None:
    if typestr not in dtypes:
        wanted = " or ".join({"<f4": "float32", "<i4": "int32", "<u4": "uint32"}[t] for t in dtypes)
        raise TypeError(f"{name}: a device array must have dtype {wanted}, got {typestr} (convert it on the "
                        f"device first, e.g. with astype)")
    if len(shape) != 2 or shape[1] != 3:
        raise ValueError(f"{name}: expected shape ({what}, 3), got {tuple(shape)}")
    if not contiguous:
        raise ValueError(f"{name}: a device array must be C-contiguous")


def device_array(name: str, what: str, a, dtypes: tuple[str, ...]) -> DeviceArray | None:
    """The device array behind `a`, or None when `a` lives on the host."""
    cai = _interface(a)
    if cai is not None:
        shape, typestr = tuple(cai["shape"]), cai["typestr"]
        if cai.get("mask") is not None:
            raise ValueError(f"{name}: masked device arrays are not supported")
        strides = cai.get("strides")
        itemsize = int(typestr[2:]) if typestr[2:].isdigit() else 0
        contiguous = strides is None or len(shape) != 2 or shape[0] <= 1 or \
            tuple(strides) == (3 * itemsize, itemsize)
        _check(name, what, shape, typestr, contiguous, dtypes)
        # An explicit stream (None: nothing to wait for) is the producer's word; without one, as before
        # version 3 of the interface, the build waits for the legacy default stream (1).
        stream = cai["stream"] if "stream" in cai else 1
        return DeviceArray(int(cai["data"][0]), int(shape[0]), typestr, int(stream or 0), a)
    device = _dlpack_device(a)
    if device is not None and device[0] in (_KDL_CUDA, _KDL_CUDA_MANAGED):
        capsule = a.__dlpack__(stream=_core.cuda_stream())
        address, _, _, shape, strides, code, bits, lanes = _core.dlpack_view(capsule)
        typestr = _DLPACK_TYPESTR.get((code, bits), f"dlpack(code={code}, bits={bits})") if lanes == 1 else "vector"
        contiguous = strides is None or len(shape) != 2 or shape[0] <= 1 or tuple(strides) == (3, 1)
        _check(name, what, shape, typestr, contiguous, dtypes)
        return DeviceArray(int(address), int(shape[0]), typestr, 0, (a, capsule))
    return None


def build(vertices, faces, *, builder: str, treelet_size: int, rounds: int, gamma: int, gamma_growth: int,
          split_budget: float, ci: float, ct: float):
    """Runs the CUDA build; returns (native DeviceBvh, vertices, faces) with the inputs it read kept alive."""
    require()
    config = (builder, int(treelet_size), int(rounds), int(gamma), int(gamma_growth), float(split_budget),
              float(ci), float(ct))
    dv = device_array("vertices", "V", vertices, ("<f4",))
    df = device_array("faces", "F", faces, ("<i4", "<u4"))
    if dv is not None and df is not None:
        for stream in {dv.stream, df.stream} - {0}:
            _core.cuda_wait_for_stream(stream)
        native = _core.build_cuda_device(dv.address, dv.rows, df.address, df.rows, df.typestr == "<i4", 0, *config)
        return native, vertices, faces
    if dv is not None or df is not None:
        raise TypeError("vertices, faces: pass both on the GPU or both on the host, not one of each")
    v = _validate.vertices(vertices)
    f = _validate.faces(faces, v.shape[0])
    return _core.build_cuda_host(v, f, *config), v, f
