"""Watertightness (Woop, Benthin & Wald 2013): rays aimed exactly at the vertices and edge midpoints of a closed
mesh, where they cross shared edges, never slip through; nor when the mesh sits 1e5 from the origin (there at most
0.002% may miss, the bar of Embree's own verify test)."""

from __future__ import annotations

import numpy as np
import pytest

import trbvh

trimesh = pytest.importorskip("trimesh")

RAYS_PER_TARGET = 3


def aimed_rays(vertices: np.ndarray, faces: np.ndarray, seed: int):
    """Rays from outside the sphere-like closed mesh, each passing exactly through a vertex or an edge midpoint
    (as float32 computes them): origin = target + 3·radius·g with g within 53° of the outward radial direction,
    so no ray grazes the surface, and direction = target − origin (exact in float32 here)."""
    edges = np.unique(np.sort(np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]]), axis=1), axis=0)
    midpoints = (vertices[edges[:, 0]] + vertices[edges[:, 1]]) / np.float32(2)
    targets = np.repeat(np.concatenate([vertices, midpoints]).astype(np.float32), RAYS_PER_TARGET, axis=0)
    center = vertices.astype(np.float64).mean(axis=0)
    outward = targets - center
    radius = float(np.linalg.norm(outward, axis=1).mean())
    outward /= np.linalg.norm(outward, axis=1, keepdims=True)
    rng = np.random.default_rng(seed)
    jitter = rng.normal(size=outward.shape)
    jitter /= np.linalg.norm(jitter, axis=1, keepdims=True)
    away = outward + 0.8 * jitter
    away /= np.linalg.norm(away, axis=1, keepdims=True)
    origins = (targets + 3.0 * radius * away).astype(np.float32)
    return origins, (targets - origins).astype(np.float32)


def sphere(offset: float):
    s = trimesh.creation.icosphere(subdivisions=5, radius=1.0)
    return (s.vertices + offset).astype(np.float32), s.faces.astype(np.int32)


@pytest.mark.parametrize("builder", ["trbvh", "lbvh", "sweep_sah"])
def test_rays_through_vertices_and_edges_never_miss(builder):
    vertices, faces = sphere(0.0)
    origins, directions = aimed_rays(vertices, faces, seed=0)
    hits = trbvh.build(vertices, faces, builder=builder).intersect(origins, directions)
    misses = int((hits.prim < 0).sum())
    print(f"{builder}: {misses} of {len(hits)} rays through vertices and edge midpoints miss")
    assert misses == 0
    assert np.all(hits.t <= 1.0 + 1e-5), "the first hit is at or before the aimed-at point"


@pytest.mark.parametrize("builder", ["trbvh", "lbvh", "sweep_sah"])
def test_rays_through_vertices_and_edges_far_from_the_origin_rarely_miss(builder):
    vertices, faces = sphere(1e5)
    origins, directions = aimed_rays(vertices, faces, seed=1)
    hits = trbvh.build(vertices, faces, builder=builder).intersect(origins, directions)
    rate = float((hits.prim < 0).mean())
    print(f"{builder}, mesh at 1e5: {int((hits.prim < 0).sum())} of {len(hits)} rays miss (rate {rate:.2e})")
    assert rate <= 2e-5


def test_occluded_rays_through_vertices_and_edges_are_all_blocked():
    vertices, faces = sphere(0.0)
    origins, directions = aimed_rays(vertices, faces, seed=2)
    assert trbvh.build(vertices, faces).occluded(origins, directions).all()
