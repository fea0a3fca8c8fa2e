"""Checks on the arrays of Bvh.to_numpy() that every builder's output must pass, and Eq. 1 recomputed in float64."""

from __future__ import annotations

import numpy as np

KEYS = {"bounds", "children", "prim_start", "prim_count", "prim_ids"}


def assert_valid_bvh(arrays: dict, vertices: np.ndarray, faces: np.ndarray, *, allow_duplicates: bool = False) -> None:
    """Every node is reached exactly once from the root; children lie inside their parents; every triangle is
    referenced by a leaf whose box holds it (exactly once unless the builder splits triangles)."""
    assert set(arrays) == KEYS
    bounds, children = arrays["bounds"], arrays["children"]
    start, count, prim_ids = arrays["prim_start"], arrays["prim_count"], arrays["prim_ids"]
    n = bounds.shape[0]
    assert bounds.dtype == np.float32 and bounds.shape == (n, 2, 3)
    for key in ("children", "prim_start", "prim_count", "prim_ids"):
        assert arrays[key].dtype == np.int32, key
    assert children.shape == (n, 2) and start.shape == (n,) and count.shape == (n,)
    num_faces = faces.shape[0]
    if num_faces == 0:
        assert n == 0 and prim_ids.size == 0
        return
    assert n >= 1

    leaf = children[:, 0] < 0
    assert np.all((children[:, 1] < 0) == leaf), "a node has exactly one child"
    assert np.all(count[~leaf] == 0), "internal nodes carry no references"
    assert np.all(count[leaf] >= 1), "a leaf holds at least one reference"

    # Reached exactly once from the root: count parent links.
    inner = np.flatnonzero(~leaf)
    kids = children[inner].ravel()
    if kids.size:
        assert kids.min() > 0 and kids.max() < n, "child ids in range and never the root"
    parents_of = np.bincount(kids, minlength=n)
    assert parents_of[0] == 0 and np.all(parents_of[1:] == 1), "every node but the root has exactly one parent"
    parent = np.full(n, -1)
    parent[children[inner, 0]] = inner
    parent[children[inner, 1]] = inner
    reached = np.zeros(n, dtype=bool)
    reached[0] = True
    frontier = np.array([0])
    while frontier.size:
        nxt = children[frontier][~leaf[frontier]].ravel()
        assert not reached[nxt].any(), "a node is reached twice"
        reached[nxt] = True
        frontier = nxt
    assert reached.all(), "some node is not reachable from the root"

    # Children inside parents.
    for side in (0, 1):
        c = children[inner, side]
        assert np.all(bounds[c, 0] >= bounds[inner, 0]) and np.all(bounds[c, 1] <= bounds[inner, 1]), \
            "a child's box pokes out of its parent's"

    # Leaves' reference ranges tile prim_ids; every triangle sits in a leaf whose box holds it.
    leaves = np.flatnonzero(leaf)
    order = np.argsort(start[leaves], kind="stable")
    s, c = start[leaves][order], count[leaves][order]
    assert s[0] == 0 and np.all(s[1:] == s[:-1] + c[:-1]) and s[-1] + c[-1] == prim_ids.size, \
        "leaf ranges tile prim_ids"
    assert prim_ids.min() >= 0 and prim_ids.max() < num_faces
    hist = np.bincount(prim_ids, minlength=num_faces)
    if allow_duplicates:
        assert hist.min() >= 1, "a triangle is in no leaf"
    else:
        assert np.all(hist == 1), "a triangle is not in exactly one leaf"
    owner = np.repeat(leaves[order], c)
    tri = vertices[faces[prim_ids]]
    lo, hi = tri.min(axis=1), tri.max(axis=1)
    if not allow_duplicates:
        assert np.all(bounds[owner, 0] <= lo) and np.all(bounds[owner, 1] >= hi), "a leaf's box misses its triangle"
    else:
        inside = np.all(bounds[owner, 0] <= hi, axis=1) & np.all(bounds[owner, 1] >= lo, axis=1)
        assert inside.all(), "a leaf's box does not touch its triangle"


def sah_cost_float64(arrays: dict, ci: float = 1.2, ct: float = 1.0) -> float:
    """Eq. 1 of the paper, Cl = 0, over the final tree, in float64 (ratios taken as 1 if the root has no area)."""
    bounds = arrays["bounds"].astype(np.float64)
    if bounds.shape[0] == 0:
        return 0.0
    d = bounds[:, 1] - bounds[:, 0]
    area = d[:, 0] * d[:, 1] + d[:, 1] * d[:, 2] + d[:, 2] * d[:, 0]
    ratio = area / area[0] if area[0] > 0 else np.ones_like(area)
    leaf = arrays["children"][:, 0] < 0
    return float(ci * ratio[~leaf].sum() + ct * (ratio[leaf] * arrays["prim_count"][leaf]).sum())
