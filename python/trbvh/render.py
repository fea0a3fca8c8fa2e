"""Images through the library's own ray queries: ambient occlusion, and traversal steps per pixel.

Ambient occlusion: a primary ray per pixel, and from its hit `samples` cosine-weighted rays of length `radius`
asked only whether they are blocked (Bvh.occluded); the pixel's brightness is the unblocked fraction times a
headlight term. The heat map counts, for each pixel's primary ray, the BVH nodes its traversal visits
(internal nodes and leaves; Bvh.intersect(count_steps=True)): a BVH of lower quality makes rays visit more.
"""

from __future__ import annotations

import numpy as np

from .rays import _cosine_hemisphere


def _primary(bvh, camera, width: int, height: int, threads, count_steps: bool = False):
    o, d = camera.rays(width, height)
    return o, d, bvh.intersect(o, d, threads=threads, count_steps=count_steps)


def ambient_occlusion(bvh, mesh, camera, width: int, height: int, *, samples: int = 8, radius: float | None = None,
                      seed: int = 0, threads: int | None = None) -> np.ndarray:
    """(height, width) float32 brightness in [0, 1]: for each pixel whose primary ray hits, the fraction of
    ``samples`` occlusion rays of length ``radius`` (default 10% of the scene's diagonal) that escape, times
    0.35 + 0.65·|cos| of the angle between the camera ray and the surface; 1 for background pixels."""
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or samples < 1:
        raise ValueError(f"samples: expected a positive int, got {samples!r}")
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    diagonal = float(np.linalg.norm(vertices.max(axis=0) - vertices.min(axis=0)))
    if radius is None:
        radius = 0.1 * diagonal
    if not (np.isfinite(radius) and radius > 0):
        raise ValueError(f"radius: expected a positive finite length, got {radius!r}")
    o, d, hits = _primary(bvh, camera, width, height, threads)
    hit = hits.hit
    image = np.ones(width * height, dtype=np.float32)
    if not hit.any():
        return image.reshape(height, width)
    corners = vertices[faces[hits.prim[hit]]]
    normal = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    length = np.linalg.norm(normal, axis=1, keepdims=True)
    normal = np.divide(normal, length, out=np.zeros_like(normal), where=length > 0)
    view = d[hit].astype(np.float64)
    cos = np.einsum("nd,nd->n", normal, view)
    normal *= np.where(cos > 0, -1.0, 1.0)[:, None]
    point = o[hit].astype(np.float64) + hits.t[hit, None].astype(np.float64) * view
    origin = np.repeat(point + normal * (1e-4 * diagonal), samples, axis=0)
    rng = np.random.default_rng(seed)
    blocked = bvh.occluded(origin, _cosine_hemisphere(np.repeat(normal, samples, axis=0), rng), 0.0, radius,
                           threads=threads)
    unblocked = 1.0 - blocked.reshape(-1, samples).mean(axis=1)
    image[hit] = unblocked * (0.35 + 0.65 * np.abs(cos))
    return image.reshape(height, width)


def traversal_steps(bvh, camera, width: int, height: int, *, threads: int | None = None) -> np.ndarray:
    """(height, width) int32: the traversal steps of each pixel's primary ray."""
    _, _, hits = _primary(bvh, camera, width, height, threads, count_steps=True)
    return hits.steps.reshape(height, width)


def _pyplot():
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:  # an optional dependency (the "bench" and "test" extras)
        raise RuntimeError("render: writing PNGs needs matplotlib (pip install matplotlib)") from None
    return plt


def save_gray(path, image: np.ndarray) -> None:
    """Writes a brightness image in [0, 1] as a PNG of its own size."""
    _pyplot().imsave(path, np.clip(image, 0.0, 1.0), cmap="gray", vmin=0.0, vmax=1.0)


def save_heatmap(path, steps: np.ndarray, vmax: float | None = None) -> float:
    """Writes steps per pixel as a PNG of its own size in the 'inferno' colour map, from 0 to ``vmax``
    (default: the 99th percentile, so that a few long rays do not wash the image out); returns the vmax used."""
    if vmax is None:
        vmax = max(1.0, float(np.percentile(steps, 99)))
    _pyplot().imsave(path, steps.astype(np.float32), cmap="inferno", vmin=0.0, vmax=vmax)
    return float(vmax)
