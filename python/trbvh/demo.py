"""The built-in demo scene: a procedural town with very uneven triangle sizes, needing no file.

Large triangles (a coarsely tessellated ground, building walls and roofs) sit beside many tiny ones (low-poly
props scattered over the ground and the roofs), the mix that makes architectural scenes hard for LBVH.
"""

from __future__ import annotations

import numpy as np

from . import _core
from .mesh import Mesh

_EXTENT = 100.0


def _grid_ground(cells: int) -> tuple[np.ndarray, np.ndarray]:
    t = np.linspace(-_EXTENT, _EXTENT, cells + 1, dtype=np.float64)
    x, y = np.meshgrid(t, t, indexing="ij")
    v = np.stack([x.ravel(), y.ravel(), np.zeros(x.size)], axis=1)
    i = np.arange(cells)[:, None] * (cells + 1) + np.arange(cells)[None, :]
    a, b, c, d = i.ravel(), i.ravel() + 1, i.ravel() + cells + 1, i.ravel() + cells + 2
    f = np.concatenate([np.stack([a, c, b], 1), np.stack([b, c, d], 1)])
    return v, f


def _boxes(lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Open-bottomed boxes: 8 corners and 10 triangles (4 walls, roof) each."""
    n = lo.shape[0]
    bits = np.array([[(k >> 0) & 1, (k >> 1) & 1, (k >> 2) & 1] for k in range(8)], dtype=np.float64)
    v = lo[:, None, :] + bits[None, :, :] * (hi - lo)[:, None, :]
    quads = np.array([[0, 1, 5, 4], [1, 3, 7, 5], [3, 2, 6, 7], [2, 0, 4, 6], [4, 5, 7, 6]])
    tri = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    f = tri[None, :, :] + 8 * np.arange(n)[:, None, None]
    return v.reshape(-1, 3), f.reshape(-1, 3)


def _sphere_template(stacks: int, slices: int) -> tuple[np.ndarray, np.ndarray]:
    theta = np.linspace(0, np.pi, stacks + 1)
    phi = np.linspace(0, 2 * np.pi, slices, endpoint=False)
    th, ph = np.meshgrid(theta, phi, indexing="ij")
    v = np.stack([np.sin(th) * np.cos(ph), np.sin(th) * np.sin(ph), np.cos(th)], -1).reshape(-1, 3)
    faces = []
    for s in range(stacks):
        for k in range(slices):
            a, b = s * slices + k, s * slices + (k + 1) % slices
            c, d = a + slices, b + slices
            if s > 0:
                faces.append([a, b, c])
            if s < stacks - 1:
                faces.append([b, d, c])
    return v, np.array(faces)


def demo_scene(triangles: int = 1_000_000, seed: int = 0) -> Mesh:
    """A procedural town of exactly `triangles` triangles (at least 100): ground, buildings, fine props."""
    if isinstance(triangles, bool) or not isinstance(triangles, (int, np.integer)):
        raise TypeError(f"triangles: expected an int, got {type(triangles).__name__}")
    if triangles < 100:
        raise ValueError(f"triangles: must be >= 100, got {triangles}")
    if triangles > _core.MAX_TRIANGLES:
        raise ValueError(f"triangles: at most {_core.MAX_TRIANGLES} (the most a BVH indexes), got {triangles}")
    rng = np.random.default_rng(seed)
    parts_v, parts_f, count = [], [], 0

    def add(v, f):
        nonlocal count
        parts_f.append(f + sum(p.shape[0] for p in parts_v))
        parts_v.append(v)
        count += f.shape[0]

    cells = max(1, int(np.sqrt(triangles * 0.002 / 2)))
    add(*_grid_ground(cells))

    n_buildings = max(2, int(triangles * 0.02 / 10))
    footprint = rng.uniform(2.0, 12.0, size=(n_buildings, 2))
    base = rng.uniform(-_EXTENT * 0.9, _EXTENT * 0.9, size=(n_buildings, 2))
    height = rng.lognormal(mean=2.5, sigma=0.6, size=n_buildings).clip(3.0, 80.0)
    lo = np.column_stack([base, np.zeros(n_buildings)])
    hi = np.column_stack([base + footprint, height])
    add(*_boxes(lo, hi))

    sv, sf = _sphere_template(5, 8)
    remaining = triangles - count
    n_props = -(-remaining // sf.shape[0])
    on_roof = rng.random(n_props) < 0.3
    which = rng.integers(0, n_buildings, size=n_props)
    centers = np.column_stack([rng.uniform(-_EXTENT, _EXTENT, size=(n_props, 2)), np.zeros(n_props)])
    roof_xy = lo[which, :2] + rng.random((n_props, 2)) * footprint[which]
    centers[on_roof, :2] = roof_xy[on_roof]
    centers[on_roof, 2] = hi[which[on_roof], 2]
    radius = rng.lognormal(mean=-1.5, sigma=0.7, size=n_props).clip(0.02, 2.0)
    centers[:, 2] += radius
    v = (centers[:, None, :] + radius[:, None, None] * sv[None, :, :]).reshape(-1, 3)
    f = (sf[None, :, :] + sv.shape[0] * np.arange(n_props)[:, None, None]).reshape(-1, 3)[:remaining]
    add(v, f)

    vertices = np.concatenate(parts_v).astype(np.float32)
    faces = np.concatenate(parts_f).astype(np.int32)
    return Mesh(np.ascontiguousarray(vertices), np.ascontiguousarray(faces))
