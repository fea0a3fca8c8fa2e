"""Checks of the caller's arrays: dtype (TypeError) and shape (ValueError), naming the array.

Values are checked in C++ (finite coordinates, indices in range), where a message names the first bad row.
"""

from __future__ import annotations

import numpy as np

from . import _core

_INDEX_DTYPES = (np.dtype(np.int32), np.dtype(np.uint32))


def _as_array(name: str, a) -> np.ndarray:
    try:
        return np.asarray(a)
    except Exception as exc:  # ragged lists, objects without __array__
        raise TypeError(f"{name}: cannot be read as an array ({exc})") from None


def _check_shape(name: str, a: np.ndarray, what: str) -> None:
    if a.ndim != 2 or a.shape[1] != 3:
        raise ValueError(f"{name}: expected shape ({what}, 3), got {a.shape}")


def vertices(a) -> np.ndarray:
    """(V, 3) float32, C-contiguous. Floating dtypes are accepted (float64 is rounded to float32, the
    library's precision); integer dtypes only where float32 holds every value (int8/16, uint8/16)."""
    a = _as_array("vertices", a)
    if a.dtype.kind == "f":
        pass
    elif a.dtype.kind in "iu" and np.can_cast(a.dtype, np.float32, casting="safe"):
        pass
    else:
        raise TypeError(f"vertices: dtype {a.dtype} does not convert losslessly to float32")
    _check_shape("vertices", a, "V")
    with np.errstate(over="ignore"):
        return np.ascontiguousarray(a, dtype=np.float32)


def faces(a, num_vertices: int, skip_invalid: bool = False) -> np.ndarray:
    """(F, 3) int32 or uint32, C-contiguous. Other integer dtypes are converted once their values are
    known to fit (with skip_invalid, an index out of range becomes -1, which C++ then skips with its
    triangle); non-integer dtypes raise TypeError."""
    a = _as_array("faces", a)
    if a.dtype.kind not in "iu":
        raise TypeError(f"faces: dtype {a.dtype} is not an integer type")
    _check_shape("faces", a, "F")
    if a.dtype in _INDEX_DTYPES:
        return np.ascontiguousarray(a)
    if a.dtype.itemsize < 4:
        return np.ascontiguousarray(a, dtype=np.int32)
    bad = (a < 0) | (a >= num_vertices)
    if skip_invalid:
        return np.ascontiguousarray(np.where(bad, -1, a), dtype=np.int32)
    if bad.any():
        row = int(np.argmax(bad.any(axis=1)))
        col = int(np.argmax(bad[row]))
        value = int(a[row, col])
        if value < 0:
            raise ValueError(f"faces: row {row} has negative index {value}")
        raise ValueError(f"faces: row {row} has index {value} out of range for {num_vertices} vertices")
    return np.ascontiguousarray(a, dtype=np.int32)


def threads(t) -> int:
    """None (all cores) or an int from 1 to _core.MAX_THREADS; 0 is passed for None."""
    if t is None:
        return 0
    if isinstance(t, bool) or not isinstance(t, (int, np.integer)):
        raise TypeError(f"threads: expected None or an int, got {type(t).__name__}")
    if t < 1:
        raise ValueError(f"threads: must be >= 1, got {t}")
    if t > _core.MAX_THREADS:
        raise ValueError(f"threads: must be at most {_core.MAX_THREADS}, got {t}")
    return int(t)


def integer(name: str, x) -> int:
    """A build parameter that must be an int (numpy integers too, not bool) within int32; its range is the C++
    config's to check."""
    if isinstance(x, bool) or not isinstance(x, (int, np.integer)):
        raise TypeError(f"{name}: expected an int, got {type(x).__name__}")
    if not -(2**31) <= x < 2**31:
        raise ValueError(f"{name}: {x} is out of range")
    return int(x)


def real(name: str, x) -> float:
    """A build parameter that must be a real number (int or float, numpy's too, not bool or str); its range is
    the C++ config's to check."""
    if isinstance(x, bool) or not isinstance(x, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name}: expected a number, got {type(x).__name__}")
    return float(x)
