"""The CPU radix sort (stage 2): ascending over the compared bits, stable, the same at any thread count."""

import numpy as np
import pytest

from trbvh import _core


def reference(keys, values, key_bits):
    compared = keys & np.uint64((1 << key_bits) - 1) if key_bits < 64 else keys
    order = np.argsort(compared, kind="stable")
    return keys[order], values[order]


def clustered_keys(rng, n):
    """Keys in clusters that differ in a few middle bits and in low bits, with many exact repeats: long runs of
    keys equal in a bucket's top bits, which are sorted again over the bits below."""
    bases = rng.integers(0, 1 << 59, size=8, dtype=np.uint64)
    middle = rng.integers(0, 4, size=n, dtype=np.uint64) << np.uint64(30)
    keys = bases[rng.integers(0, 8, size=n)] + middle + rng.integers(0, 1 << 12, size=n, dtype=np.uint64)
    keys[rng.random(n) < 0.3] = bases[0]
    return keys


@pytest.mark.parametrize("n", [0, 1, 2, 33, 1000, 200_000])
@pytest.mark.parametrize("kind", ["uniform", "clustered", "few_values"])
def test_sort_matches_a_stable_argsort(n, kind):
    rng = np.random.default_rng(n)
    if kind == "uniform":
        keys = rng.integers(0, 1 << 60, size=n, dtype=np.uint64)
    elif kind == "clustered":
        keys = clustered_keys(rng, n)
    else:
        keys = rng.integers(0, 5, size=n, dtype=np.uint64) << np.uint64(40)
    values = np.arange(n, dtype=np.int32)
    expected = reference(keys, values, 60)
    for threads in (1, 2, 3):
        got = _core.radix_sort_pairs(keys, values, 60, threads)
        np.testing.assert_array_equal(got[0], expected[0])
        np.testing.assert_array_equal(got[1], expected[1])


def test_bits_above_key_bits_are_not_compared():
    rng = np.random.default_rng(5)
    keys = rng.integers(0, 1 << 63, size=50_000, dtype=np.uint64)
    values = rng.integers(-1000, 1000, size=50_000).astype(np.int32)
    got = _core.radix_sort_pairs(keys, values, 20, 2)
    expected = reference(keys, values, 20)
    np.testing.assert_array_equal(got[0], expected[0])
    np.testing.assert_array_equal(got[1], expected[1])
