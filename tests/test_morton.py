"""The 60-bit Morton codes of §3.1 against a straightforward Python reference."""

import numpy as np
import pytest

import trbvh

# The CPU build computes codes by BMI2's bit deposit where the processor runs it fast, else by shifts and masks.
METHODS = ["fastest", "portable"]


def reference_codes(points, lo, hi):
    """Quantize each axis to 20 bits in float32 (cell = floor((p - lo) * 2^20 / extent), clamped), then
    interleave bit by bit with x most significant: 60 bits in all."""
    points = np.asarray(points, dtype=np.float32)
    lo = np.asarray(lo, dtype=np.float32)
    hi = np.asarray(hi, dtype=np.float32)
    extent = hi - lo
    with np.errstate(divide="ignore"):
        scale = np.where(extent > 0, np.float32(1048576.0) / extent, np.float32(0)).astype(np.float32)
    q = ((points - lo) * scale).astype(np.float32)
    cells = np.clip(np.floor(np.nan_to_num(q, nan=0.0)), 0, 2**20 - 1).astype(np.int64)
    codes = []
    for x, y, z in cells:
        c = 0
        for bit in range(20):
            c |= ((int(x) >> bit) & 1) << (3 * bit + 2)
            c |= ((int(y) >> bit) & 1) << (3 * bit + 1)
            c |= ((int(z) >> bit) & 1) << (3 * bit)
        codes.append(c)
    return np.array(codes, dtype=np.uint64)


@pytest.mark.parametrize("method", METHODS)
def test_morton_codes_match_reference_on_random_points(method):
    rng = np.random.default_rng(1)
    lo, hi = np.array([-3.0, 0.5, 10.0]), np.array([7.0, 0.75, 1e4])
    points = rng.uniform(lo, hi, size=(2000, 3)).astype(np.float32)
    got = trbvh._core.morton_codes(points, lo.tolist(), hi.tolist(), method)
    np.testing.assert_array_equal(got, reference_codes(points, lo, hi))


@pytest.mark.parametrize("method", METHODS)
def test_morton_codes_at_the_extremes(method):
    lo, hi = [0.0, 0.0, 0.0], [1.0, 2.0, 4.0]
    points = np.array([
        lo, hi, [1.0, 0.0, 0.0], [0.0, 2.0, 0.0], [0.0, 0.0, 4.0],
        [-1.0, -5.0, -9.0],               # below the grid: clamped to cell 0
        [3.0, 9.0, 99.0],                 # above the grid: clamped to the last cell
        np.nextafter(np.float32(1.0), np.float32(0.0)) * np.array([1.0, 2.0, 4.0]),
    ], dtype=np.float32)
    got = trbvh._core.morton_codes(points, lo, hi, method)
    np.testing.assert_array_equal(got, reference_codes(points, lo, hi))
    assert got[0] == 0
    assert int(got[1]) == 2**60 - 1, "the far corner sets all 60 bits"


@pytest.mark.parametrize("method", METHODS)
def test_flat_axis_maps_to_cell_zero(method):
    points = np.array([[0.5, 3.0, 0.5], [0.25, 3.0, 0.75]], dtype=np.float32)
    got = trbvh._core.morton_codes(points, [0, 3, 0], [1, 3, 1], method)
    np.testing.assert_array_equal(got, reference_codes(points, [0, 3, 0], [1, 3, 1]))
    assert all((int(c) >> 1) & 0x249249249249249 == 0 for c in got)  # no y bit set


def test_both_methods_give_the_same_codes_on_a_million_points():
    """Every cell coordinate's bits land in the same places, NaN and out-of-grid points included."""
    rng = np.random.default_rng(7)
    points = rng.uniform(-0.1, 1.1, size=(1_000_000, 3)).astype(np.float32)
    points[::1000] = np.nan
    fastest = trbvh._core.morton_codes(points, [0, 0, 0], [1, 1, 1], "fastest")
    portable = trbvh._core.morton_codes(points, [0, 0, 0], [1, 1, 1], "portable")
    np.testing.assert_array_equal(fastest, portable)
    assert isinstance(trbvh._core.morton_uses_pdep(), bool)


def test_unknown_method_is_refused():
    with pytest.raises(ValueError, match="method"):
        trbvh._core.morton_codes(np.zeros((1, 3), np.float32), [0, 0, 0], [1, 1, 1], "fast")
