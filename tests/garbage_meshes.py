"""Garbage geometry for the robustness tests and benchmark, after Embree's verify suite."""

from __future__ import annotations

import numpy as np


def garbage(num_vertices: int, num_faces: int, seed: int, *, exponents: tuple[int, int] | None = None):
    """Random 32-bit patterns read as float32 vertices and random int32 faces, about a tenth of their indices out
    of range or negative. With all 256 exponents the patterns hold NaNs, infinities, denormals and ±3e38; with
    `exponents` (lo, hi) a quarter of the values get exponent 255 (NaN or infinity) and the rest one in [lo, hi]
    (biased, so 127 is 2^0), a finite garbage of magnitudes a scene can hold."""
    rng = np.random.default_rng(seed)
    bits = rng.integers(0, 2**32, size=(num_vertices, 3), dtype=np.uint64).astype(np.uint32)
    if exponents is not None:
        exponent = np.where(rng.uniform(size=bits.shape) < 0.25, 255,
                            rng.integers(exponents[0], exponents[1] + 1, size=bits.shape)).astype(np.uint32)
        bits = (bits & np.uint32(0x807FFFFF)) | (exponent << np.uint32(23))
    vertices = bits.view(np.float32)
    spill = num_vertices // 20
    faces = rng.integers(-spill, num_vertices + spill, size=(num_faces, 3)).astype(np.int32)
    return vertices, faces
