"""trbvh.optimal_treelet(): the optimal binary tree over a few treelet leaves, by the DP of the paper (§4.3)."""

from __future__ import annotations

import numbers

import numpy as np

from . import _core


def _float_array(name: str, a, shape_text: str, ndim: int) -> np.ndarray:
    try:
        arr = np.asarray(a)
    except Exception as exc:  # ragged lists, objects without __array__
        raise TypeError(f"{name}: cannot be read as an array ({exc})") from None
    if arr.dtype.kind not in "fiu" or arr.dtype == np.bool_:
        raise TypeError(f"{name}: expected a numeric array, got dtype {arr.dtype}")
    if arr.ndim != ndim:
        raise ValueError(f"{name}: expected shape {shape_text}, got {arr.shape}")
    with np.errstate(over="ignore"):
        arr = np.ascontiguousarray(arr, dtype=np.float32)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name}: every value must be finite (in float32)")
    return arr


def _positive(name: str, x) -> float:
    if isinstance(x, bool) or not isinstance(x, numbers.Real):
        raise TypeError(f"{name}: expected a real number, got {type(x).__name__}")
    if not (np.isfinite(x) and x > 0):
        raise ValueError(f"{name}: must be a positive finite number, got {x}")
    return float(x)


def _topology(p_opt: np.ndarray, s: int):
    if s & (s - 1) == 0:
        return s.bit_length() - 1
    p = int(p_opt[s])
    return (_topology(p_opt, p), _topology(p_opt, s ^ p))


def optimal_treelet(lo, hi, leaf_cost, leaf_count, ci: float = 1.2, ct: float = 1.0):
    """The optimal tree over n = 2..8 treelet leaves and its SAH cost (Alg. 2 with Alg. 3's enumeration).

    lo, hi: (n, 3) box corners of the leaves; leaf_cost: (n,) each leaf's C(n) of Eq. 2 (for a single
    triangle, ct times its box's area); leaf_count: (n,) references under each leaf (N(n), >= 1).
    ci, ct: the SAH constants. Areas are half surface areas (dx·dy + dy·dz + dz·dx), in float32 as in the
    builder.

    Returns (cost, topology). cost is c_opt of Eq. 2 for the whole set: the cheaper of the best binary tree
    (Ci·A + costs of the two subtrees) and collapsing everything into one leaf (Ct·A·N). topology is the best
    binary tree as nested pairs: a leaf is its index into the inputs, an internal node the tuple
    (left, right); e.g. ((0, 2), 1). The subtree holding the first leaf of a node is always on its right.
    """
    lo = _float_array("lo", lo, "(n, 3)", 2)
    n = lo.shape[0]
    if lo.shape[1] != 3 or not 2 <= n <= 8:
        raise ValueError(f"lo: expected shape (n, 3) with n from 2 to 8, got {lo.shape}")
    hi = _float_array("hi", hi, "(n, 3)", 2)
    if hi.shape != lo.shape:
        raise ValueError(f"hi: expected shape {lo.shape} like lo, got {hi.shape}")
    if np.any(lo > hi):
        raise ValueError("lo, hi: every box needs lo <= hi on each axis")
    cost = _float_array("leaf_cost", leaf_cost, "(n,)", 1)
    if cost.shape != (n,):
        raise ValueError(f"leaf_cost: expected shape ({n},), got {cost.shape}")
    if np.any(cost < 0):
        raise ValueError("leaf_cost: costs must be >= 0")
    count = np.asarray(leaf_count)
    if count.dtype.kind not in "iu":
        raise TypeError(f"leaf_count: expected an integer array, got dtype {count.dtype}")
    if count.shape != (n,):
        raise ValueError(f"leaf_count: expected shape ({n},), got {count.shape}")
    if np.any(count < 1) or np.any(count > 2**27):
        raise ValueError("leaf_count: counts must be between 1 and 2**27")
    c_opt, p_opt, _ = _core.treelet_dp(lo, hi, cost, count.astype(np.int32), _positive("ci", ci),
                                       _positive("ct", ct))
    full = (1 << n) - 1
    return float(c_opt[full]), _topology(p_opt, full)
