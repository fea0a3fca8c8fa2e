"""The treelet DP (paper §4.3, Alg. 2 + 3): optimal against a brute force over every tree, the warp form equal to
the one-thread form bit for bit, and trbvh.optimal_treelet's interface."""

from __future__ import annotations

import numpy as np
import pytest

import trbvh
from trbvh import _core

CI, CT = 1.2, 1.0


def random_treelet(rng, n: int, ties: bool = False):
    """n leaf boxes with costs and counts as a fitted tree has them: C ≤ Ct·A·N, N ≥ 1. With ties, boxes and
    costs repeat and some boxes are flat, so that many partitions cost the same."""
    lo = rng.uniform(-10, 10, size=(n, 3)).astype(np.float32)
    hi = lo + rng.exponential(2.0, size=(n, 3)).astype(np.float32)
    count = rng.integers(1, 6, size=n).astype(np.int32)
    if ties:
        src = rng.integers(0, max(1, n // 2), size=n)
        lo, hi, count = lo[src], hi[src], count[src]
        flat = rng.random(n) < 0.3
        hi[flat, 2] = lo[flat, 2]
    d = (hi - lo).astype(np.float64)
    area = d[:, 0] * d[:, 1] + d[:, 1] * d[:, 2] + d[:, 2] * d[:, 0]
    scale = np.full(n, 0.75) if ties else rng.uniform(0.4, 1.0, size=n)
    cost = (CT * area * count * scale).astype(np.float32)
    return lo, hi, cost, count


def union_area(lo, hi, leaves) -> float:
    b_lo = lo[list(leaves)].astype(np.float64).min(axis=0)
    b_hi = hi[list(leaves)].astype(np.float64).max(axis=0)
    d = b_hi - b_lo
    return float(d[0] * d[1] + d[1] * d[2] + d[2] * d[0])


def tree_cost(tree, lo, hi, cost, count) -> tuple[float, frozenset]:
    """Eq. 2 of a tree given as nested pairs, in float64: (C, leaves)."""
    if isinstance(tree, int):
        return float(cost[tree]), frozenset([tree])
    cl, ll = tree_cost(tree[0], lo, hi, cost, count)
    cr, lr = tree_cost(tree[1], lo, hi, cost, count)
    leaves = ll | lr
    a = union_area(lo, hi, leaves)
    n = sum(int(count[i]) for i in leaves)
    return min(CI * a + cl + cr, CT * a * n), leaves


def all_trees(n: int):
    """Every binary tree over leaves 0..n-1, each once, (2n-3)!! in all: leaf k is inserted on every edge (and
    above the root) of every tree over leaves 0..k-1."""
    def insert(tree, k):
        yield (tree, k)
        if not isinstance(tree, int):
            for sub in insert(tree[0], k):
                yield (sub, tree[1])
            for sub in insert(tree[1], k):
                yield (tree[0], sub)

    trees = [0]
    for k in range(1, n):
        trees = [t for tree in trees for t in insert(tree, k)]
    return trees


def leaves_of(tree) -> list[int]:
    return [tree] if isinstance(tree, int) else leaves_of(tree[0]) + leaves_of(tree[1])


@pytest.mark.parametrize("n", [2, 3, 4, 5, 6, 7])
def test_all_trees_enumerates_double_factorial_many_distinct_trees(n):
    trees = all_trees(n)
    expected = int(np.prod(np.arange(2 * n - 3, 0, -2))) if n > 1 else 1
    assert len(trees) == expected
    assert all(sorted(leaves_of(t)) == list(range(n)) for t in trees)


@pytest.mark.parametrize("n", [2, 3, 4, 5, 6, 7])
def test_optimal_cost_equals_a_float64_brute_force_over_every_tree(n):
    rng = np.random.default_rng(100 + n)
    trees = all_trees(n)
    for trial in range(4 if n < 7 else 2):
        lo, hi, cost, count = random_treelet(rng, n, ties=trial == 1)
        brute = min(tree_cost(t, lo, hi, cost, count)[0] for t in trees)
        c, topology = trbvh.optimal_treelet(lo, hi, cost, count, CI, CT)
        assert c == pytest.approx(brute, rel=2e-6)
        assert tree_cost(topology, lo, hi, cost, count)[0] == pytest.approx(brute, rel=2e-6)


def tree_cost_float32(tree, lo, hi, cost, count):
    """Eq. 2 of a tree in float32, evaluated the way the builder does: the subtree holding the lowest leaf on
    the right, (Ci·A + C(left)) + C(right), the collapse Ct·A·N winning ties. Returns (C, leaves, lo, hi)."""
    f32 = np.float32
    if isinstance(tree, int):
        return cost[tree], frozenset([tree]), lo[tree], hi[tree]
    a, b = (tree_cost_float32(t, lo, hi, cost, count) for t in tree)
    if min(a[1]) < min(b[1]):
        a, b = b, a
    leaves = a[1] | b[1]
    b_lo, b_hi = np.minimum(a[2], b[2]), np.maximum(a[3], b[3])
    dx, dy, dz = (b_hi - b_lo).astype(f32)
    area = (dx * dy + dy * dz) + dz * dx
    n = f32(sum(int(count[i]) for i in leaves))
    inner = (f32(CI) * area + a[0]) + b[0]
    leaf = (f32(CT) * area) * n
    return (leaf if leaf <= inner else inner), leaves, b_lo, b_hi


@pytest.mark.parametrize("n", [2, 3, 4, 5, 6])
def test_optimal_cost_is_the_exact_float32_minimum_over_every_tree(n):
    rng = np.random.default_rng(200 + n)
    trees = all_trees(n)
    for trial in range(3):
        lo, hi, cost, count = random_treelet(rng, n, ties=trial == 1)
        brute = min(tree_cost_float32(t, lo, hi, cost, count)[0] for t in trees)
        c, _ = trbvh.optimal_treelet(lo, hi, cost, count, CI, CT)
        assert np.float32(c) == brute


def test_collapse_wins_when_leaves_are_cheaper_together():
    # Two overlapping boxes of one reference each: an internal node costs Ci·A on top of both leaves.
    lo = np.zeros((2, 3), np.float32)
    hi = np.ones((2, 3), np.float32)
    cost = np.array([3.0, 3.0], np.float32)
    c, topology = trbvh.optimal_treelet(lo, hi, cost, np.array([1, 1]))
    assert c == pytest.approx(CT * 3.0 * 2)  # A = 3, N = 2: 6 < 1.2·3 + 3 + 3
    assert topology == (1, 0)


def test_topology_is_nested_pairs_with_the_first_leaf_on_the_right():
    rng = np.random.default_rng(7)
    lo, hi, cost, count = random_treelet(rng, 6)
    _, topology = trbvh.optimal_treelet(lo, hi, cost, count)
    assert sorted(leaves_of(topology)) == list(range(6))

    def check(t):
        if isinstance(t, tuple):
            assert len(t) == 2 and min(leaves_of(t)) in leaves_of(t[1])
            check(t[0])
            check(t[1])

    check(topology)


@pytest.mark.parametrize("form", ["warp", "batch"])
@pytest.mark.parametrize("n", [2, 3, 4, 5, 6, 7, 8])
def test_warp_and_batched_forms_equal_the_one_thread_form_bit_for_bit(n, form):
    rng = np.random.default_rng(n)
    for trial in range(40):
        lo, hi, cost, count = random_treelet(rng, n, ties=trial % 2 == 1)
        one = _core.treelet_dp(lo, hi, cost, count, CI, CT, "one_thread")
        other = _core.treelet_dp(lo, hi, cost, count, CI, CT, form)
        for a, b in zip(one, other):
            assert a.tobytes() == b.tobytes()


def test_ties_go_to_the_lowest_partition():
    # Four identical leaves: every partition of every subset costs the same.
    lo = np.zeros((4, 3), np.float32)
    hi = np.ones((4, 3), np.float32)
    cost = np.full(4, 0.5, np.float32)
    _, p_opt, _ = _core.treelet_dp(lo, hi, cost, np.ones(4, np.int32), CI, CT)
    for s in range(1, 16):
        if s & (s - 1):
            delta = s & (s - 1)
            assert p_opt[s] == delta & -delta  # Alg. 3's first partition


def test_dp_counts_are_the_references_under_each_subset():
    rng = np.random.default_rng(3)
    lo, hi, cost, count = random_treelet(rng, 5)
    _, _, n_sub = _core.treelet_dp(lo, hi, cost, count, CI, CT)
    for s in range(1, 32):
        assert n_sub[s] == sum(int(count[i]) for i in range(5) if s >> i & 1)


def _leaves(n=3):
    return np.zeros((n, 3)), np.ones((n, 3)), np.full(n, 3.0), np.ones(n, dtype=np.int32)


@pytest.mark.parametrize("n", [0, 1, 9])
def test_optimal_treelet_refuses_leaf_counts_outside_2_to_8(n):
    lo, hi, cost, count = _leaves(max(n, 1))
    with pytest.raises(ValueError, match="lo"):
        trbvh.optimal_treelet(lo[:n], hi[:n], cost[:n], count[:n])


@pytest.mark.parametrize("field,value,error", [
    ("lo", np.zeros((3, 2)), ValueError),
    ("hi", np.ones((4, 3)), ValueError),
    ("hi", -np.ones((3, 3)), ValueError),
    ("lo", np.array([["a"] * 3] * 3), TypeError),
    ("lo", np.full((3, 3), np.nan), ValueError),
    ("leaf_cost", np.ones(2), ValueError),
    ("leaf_cost", -np.ones(3), ValueError),
    ("leaf_count", np.ones(3), TypeError),
    ("leaf_count", np.zeros(3, dtype=np.int32), ValueError),
    ("ci", 0.0, ValueError),
    ("ct", "1", TypeError),
])
def test_optimal_treelet_names_the_bad_argument(field, value, error):
    lo, hi, cost, count = _leaves()
    kwargs = dict(lo=lo, hi=hi, leaf_cost=cost, leaf_count=count)
    kwargs[field] = value
    with pytest.raises(error, match=field):
        trbvh.optimal_treelet(**kwargs)
