"""Shared helpers for ray-query tests: the ray workloads of trbvh.rays, Embree (embreex) as the reference to agree
with, a float64 brute-force reference for small meshes, and the agreement measure of the Embree tests."""

from __future__ import annotations

import numpy as np
import pytest

from trbvh.rays import box_rays, diffuse_rays

__all__ = ["box_rays", "diffuse_rays", "EmbreeReference", "brute_force_closest", "disagreements",
           "assert_agrees_with_embree"]

#: Largest relative difference of two hit distances that still counts as agreement.
T_TOLERANCE = 1e-4
#: Largest fraction of rays that may disagree with Embree.
MAX_DISAGREEMENT = 1e-4


class EmbreeReference:
    """An Embree scene over one mesh (skips the test when embreex is not installed). Embree's rays start at t = 0."""

    def __init__(self, vertices: np.ndarray, faces: np.ndarray):
        rtcore_scene = pytest.importorskip("embreex.rtcore_scene")
        mesh_construction = pytest.importorskip("embreex.mesh_construction")
        self._scene = rtcore_scene.EmbreeScene()
        mesh_construction.TriangleMesh(self._scene, np.ascontiguousarray(vertices, dtype=np.float32),
                                       np.ascontiguousarray(faces, dtype=np.int32))

    def closest(self, origins: np.ndarray, directions: np.ndarray):
        """(t, prim): the nearest hit of each ray, t = inf and prim = -1 on a miss."""
        out = self._scene.run(origins, directions, output=1)
        prim = out["primID"].astype(np.int32)
        return np.where(prim >= 0, out["tfar"], np.float32(np.inf)).astype(np.float32), prim

    def occluded(self, origins: np.ndarray, directions: np.ndarray, tmax: np.ndarray) -> np.ndarray:
        """Whether each ray hits anything with t <= tmax."""
        dists = np.array(tmax, dtype=np.float32, copy=True)
        return self._scene.run(origins, directions, dists=dists, query="OCCLUDED") >= 0


def disagreements(t: np.ndarray, t_ref: np.ndarray, rel: float = T_TOLERANCE) -> np.ndarray:
    """bool per ray: one side hits and the other misses, or the distances differ by more than `rel` relative.
    Which triangle was hit is not compared: another triangle at the same distance is a tie."""
    hit, hit_ref = np.isfinite(t), np.isfinite(t_ref)
    both = hit & hit_ref
    far = np.zeros_like(hit)
    far[both] = np.abs(t[both] - t_ref[both]) > rel * np.abs(t_ref[both])
    return (hit != hit_ref) | far


def assert_agrees_with_embree(bvh, embree: EmbreeReference, origins, directions, what: str) -> float:
    """Closest hits of `bvh` against Embree's on the same rays; at most MAX_DISAGREEMENT of the rays may disagree.
    Prints and returns the measured rate."""
    hits = bvh.intersect(origins, directions)
    t_ref, _ = embree.closest(origins, directions)
    bad = disagreements(hits.t, t_ref)
    rate = float(bad.mean())
    print(f"{what}: {int(bad.sum())} of {len(bad)} rays disagree with Embree (rate {rate:.2e})")
    assert rate <= MAX_DISAGREEMENT, f"{what}: {int(bad.sum())} of {len(bad)} rays disagree with Embree " \
                                     f"(rate {rate:.2e} > {MAX_DISAGREEMENT:.0e})"
    return rate


def brute_force_closest(vertices, faces, origins, directions, tmin=0.0, tmax=np.inf):
    """(t, prim) of the nearest hit of each ray against every triangle, in float64 (Möller & Trumbore 1997); a
    reference for small meshes. Hits exactly on an edge may go either way, so compare with a tolerance."""
    v = np.asarray(vertices, dtype=np.float64)[np.asarray(faces)]
    o = np.asarray(origins, dtype=np.float64)
    d = np.asarray(directions, dtype=np.float64)
    e1, e2 = v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]
    best_t = np.full(len(o), np.inf)
    best_prim = np.full(len(o), -1, dtype=np.int32)
    tmin = np.broadcast_to(np.asarray(tmin, dtype=np.float64), (len(o),))
    tmax = np.broadcast_to(np.asarray(tmax, dtype=np.float64), (len(o),))
    for start in range(0, len(o), 256):
        sl = slice(start, start + 256)
        p = np.cross(d[sl, None, :], e2[None])
        det = np.einsum("rfk,fk->rf", p, e1)
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / det
            s = o[sl, None, :] - v[None, :, 0]
            u = np.einsum("rfk,rfk->rf", s, p) * inv
            q = np.cross(s, e1[None])
            w = np.einsum("rk,rfk->rf", d[sl], q) * inv
            t = np.einsum("fk,rfk->rf", e2, q) * inv
        ok = (det != 0) & (u >= 0) & (w >= 0) & (u + w <= 1) & (t >= tmin[sl, None]) & (t <= tmax[sl, None])
        t = np.where(ok, t, np.inf)
        best_prim[sl] = np.where(np.isfinite(t.min(axis=1)), t.argmin(axis=1), -1)
        best_t[sl] = t.min(axis=1)
    return best_t, best_prim


def nested_triangle_chain(n: int = 200, large: int = 90):
    """n triangles in the plane z = 0, shrinking geometrically, which make a chain of a tree deeper than a small
    traversal stack; and rays: `large` from above onto the centres of the larger triangles (above 2^-54, where
    float32 edge functions do not underflow), then 4 in the plane along -x that pass through every box of the
    chain (deferring a child at each level) and hit nothing edge-on. Returns (vertices, faces, origins, directions)."""
    scale = 2.0 ** (-0.6 * np.arange(n))
    corners = np.zeros((n, 3, 3))
    corners[:, 1], corners[:, 2] = [1, 0, 0], [0, 1, 0]
    corners = corners * scale[:, None, None]
    corners[:, :, 0] += 3 * scale[:, None]
    vertices = corners.reshape(-1, 3).astype(np.float32)
    faces = np.arange(3 * n, dtype=np.int32).reshape(-1, 3)
    centers = vertices.reshape(n, 3, 3)[:large].mean(axis=1)
    origins = np.concatenate([centers + np.float32([0, 0, 1]), np.float32([[10, 1e-30, 0]] * 4)])
    directions = np.concatenate([np.tile(np.float32([0, 0, -1]), (large, 1)), np.float32([[-1, 0, 0]] * 4)])
    return vertices, faces, origins, directions
