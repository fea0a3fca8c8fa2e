"""Ray queries on a Bvh: the checks of the ray arrays and the Hits they return."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Hits:
    """Closest hits of N rays: ``t`` float32 (inf on a miss), ``prim`` int32 (the triangle, -1 on a miss), and
    the barycentrics ``u``, ``v`` float32 of the triangle's second and third corners (the hit point is
    (1 - u - v)·v0 + u·v1 + v·v2; 0 on a miss). ``steps`` int32, when asked for (intersect(count_steps=True)):
    the traversal steps of each ray, internal nodes and leaves visited (0 for an invalid ray); else None.
    A query of GPU rays on the GPU gives GPU arrays of the rays' library (CuPy or PyTorch) instead of numpy."""

    t: np.ndarray
    prim: np.ndarray
    u: np.ndarray
    v: np.ndarray
    steps: np.ndarray | None = None

    @property
    def hit(self) -> np.ndarray:
        """bool (N,): whether each ray hit."""
        return self.prim >= 0

    def __len__(self) -> int:
        return int(self.t.shape[0])


def _float32(name: str, a, shape_text: str, columns: int) -> np.ndarray:
    try:
        a = np.asarray(a)
    except Exception as exc:  # ragged lists, objects without __array__
        raise TypeError(f"{name}: cannot be read as an array ({exc})") from None
    if not (a.dtype.kind == "f" or (a.dtype.kind in "iu" and np.can_cast(a.dtype, np.float32, casting="safe"))):
        raise TypeError(f"{name}: dtype {a.dtype} does not convert losslessly to float32")
    if a.ndim != 2 or a.shape[1] != columns:
        raise ValueError(f"{name}: expected shape {shape_text}, got {a.shape}")
    with np.errstate(over="ignore"):
        return np.ascontiguousarray(a, dtype=np.float32)


def _interval_end(name: str, value, n: int) -> np.ndarray:
    """A scalar (broadcast, no copy) or an (N,) array of float32."""
    try:
        a = np.asarray(value)
    except Exception as exc:
        raise TypeError(f"{name}: cannot be read as an array ({exc})") from None
    if a.dtype.kind not in "fiu" or a.dtype == np.bool_:
        raise TypeError(f"{name}: expected a number or an array of numbers, got dtype {a.dtype}")
    with np.errstate(over="ignore"):
        if a.ndim == 0:
            return np.broadcast_to(a.astype(np.float32).reshape(1), (n,))
        if a.shape != (n,):
            raise ValueError(f"{name}: expected a scalar or shape ({n},), got {a.shape}")
        return np.ascontiguousarray(a, dtype=np.float32)


def ray_arrays(origins, directions, tmin, tmax):
    """The rays of a query as float32 (N, 3) origins and directions and (N,) tmin and tmax. The rays come as
    origins (N, 3) and directions (N, 3), or as one (N, 6) array of origin|direction rows with directions
    None (as Open3D's RaycastingScene.cast_rays takes them). float64 input is rounded to float32."""
    if directions is None:
        rays = _float32("rays", origins, "(N, 6) when directions is None", 6)
        o, d = rays[:, :3], rays[:, 3:]
    else:
        o = _float32("origins", origins, "(N, 3)", 3)
        d = _float32("directions", directions, "(N, 3)", 3)
        if d.shape[0] != o.shape[0]:
            raise ValueError(f"directions: {d.shape[0]} rows, but origins has {o.shape[0]}")
    n = o.shape[0]
    return o, d, _interval_end("tmin", tmin, n), _interval_end("tmax", tmax, n)
