"""The host block cache (trbvh.host_memory): released large arrays are kept for the next build, and a build into
reused (dirty) memory gives the same BVH as one into fresh memory."""

import os
import subprocess
import sys

import numpy as np
import pytest

import trbvh
from conftest import random_mesh

# Enough triangles that a build's arrays are large blocks (1 MiB and more).
LARGE = 250_000


@pytest.fixture
def restore_limit():
    limit = trbvh.host_memory()["cache_limit_bytes"]
    yield
    trbvh.set_host_cache_limit(limit)


def test_released_build_arrays_are_kept_for_the_next_build(restore_limit):
    trbvh.set_host_cache_limit(1 << 30)
    trbvh.release_host_memory()
    assert trbvh.host_memory()["cached_bytes"] == 0
    v, f = random_mesh(LARGE, seed=1)
    bvh = trbvh.build(v, f, builder="lbvh")
    assert trbvh.host_memory()["cached_bytes"] > 0  # the build's scratch arrays, released at its end
    del bvh
    before = trbvh.host_memory()["cached_bytes"]
    trbvh.build(v, f, builder="lbvh")
    assert trbvh.host_memory()["cached_bytes"] <= before + (64 << 20)  # reused, not all mapped anew
    trbvh.release_host_memory()
    assert trbvh.host_memory() == {"cached_bytes": 0, "cache_limit_bytes": 1 << 30}


def test_limit_zero_keeps_nothing(restore_limit):
    trbvh.set_host_cache_limit(0)
    v, f = random_mesh(LARGE, seed=2)
    trbvh.build(v, f, builder="lbvh")
    assert trbvh.host_memory() == {"cached_bytes": 0, "cache_limit_bytes": 0}


def test_a_small_limit_is_never_exceeded(restore_limit):
    trbvh.set_host_cache_limit(16 << 20)
    v, f = random_mesh(LARGE, seed=3)
    trbvh.build(v, f, builder="trbvh")
    assert 0 < trbvh.host_memory()["cached_bytes"] <= 16 << 20


@pytest.mark.parametrize("builder,kw", [("lbvh", {}), ("trbvh", {}), ("trbvh", {"split_budget": 0.3}),
                                        ("sweep_sah", {})])
def test_build_into_reused_memory_equals_build_into_fresh_memory(restore_limit, builder, kw):
    v, f = random_mesh(LARGE, seed=4)
    other_v, other_f = random_mesh(LARGE + 1000, seed=5, spread=3.0)
    trbvh.set_host_cache_limit(0)  # fresh (zeroed) pages for every block
    fresh = trbvh.build(v, f, builder=builder, **kw).to_numpy()
    trbvh.set_host_cache_limit(1 << 30)
    trbvh.build(other_v, other_f, builder=builder, **kw)  # leaves its dirty blocks in the cache
    assert trbvh.host_memory()["cached_bytes"] > 0
    reused = trbvh.build(v, f, builder=builder, **kw).to_numpy()
    for key, array in fresh.items():
        np.testing.assert_array_equal(reused[key], array, err_msg=key)


@pytest.mark.parametrize("bad,error", [(-1, ValueError), (1.5, TypeError), ("1", TypeError), (True, TypeError)])
def test_bad_limit_raises(bad, error):
    with pytest.raises(error, match="limit_bytes"):
        trbvh.set_host_cache_limit(bad)


@pytest.mark.parametrize("value,limit", [("7", 7 << 20), ("0", 0), ("-5", 1 << 30), ("12abc", 1 << 30), ("", 1 << 30)])
def test_environment_sets_the_initial_limit(value, limit):
    env = {**os.environ, "TRBVH_BLOCK_CACHE_MB": value}
    out = subprocess.run([sys.executable, "-c", "import trbvh; print(trbvh.host_memory()['cache_limit_bytes'])"],
                         env=env, capture_output=True, text=True, check=True)
    assert int(out.stdout) == limit
