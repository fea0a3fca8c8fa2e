"""Where a ray query runs (Bvh.intersect/occluded's device argument), on any machine: unknown devices are refused,
and device="cuda" says why it cannot run where there is no GPU."""

from __future__ import annotations

import numpy as np
import pytest

import trbvh
from conftest import random_mesh


@pytest.fixture(scope="module")
def bvh_and_rays():
    v, f = random_mesh(500, seed=3)
    rng = np.random.default_rng(0)
    return trbvh.build(v, f), rng.normal(size=(50, 3)).astype(np.float32), rng.normal(size=(50, 3)).astype(np.float32)


@pytest.mark.parametrize("device", ["gpu", "CUDA", 0])
def test_an_unknown_device_is_refused(bvh_and_rays, device):
    bvh, o, d = bvh_and_rays
    with pytest.raises(ValueError, match="device: unknown device"):
        bvh.intersect(o, d, device=device)
    with pytest.raises(ValueError, match="device: unknown device"):
        bvh.occluded(o, d, device=device)


def test_numpy_rays_trace_on_the_cpu_by_default(bvh_and_rays):
    bvh, o, d = bvh_and_rays
    assert np.array_equal(bvh.intersect(o, d).prim, bvh.intersect(o, d, device="cpu").prim)


@pytest.mark.skipif(trbvh.cuda_available(), reason="a GPU is visible here")
def test_device_cuda_without_a_gpu_says_why(bvh_and_rays):
    bvh, o, d = bvh_and_rays
    with pytest.raises(RuntimeError, match="device='cuda'"):
        bvh.intersect(o, d, device="cuda")
    with pytest.raises(RuntimeError, match="device='cuda'"):
        bvh.occluded(o, d, device="cuda")
