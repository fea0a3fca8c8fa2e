"""Ray workloads for tests and benchmarks: diffuse bounce rays leaving the surface (the workload of the paper's
§6) and random rays inside the scene's box."""

from __future__ import annotations

import numpy as np


def _mesh_arrays(mesh):
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    if vertices.ndim != 2 or vertices.shape[1] != 3 or vertices.shape[0] == 0:
        raise ValueError(f"mesh.vertices: expected shape (V, 3) with V > 0, got {vertices.shape}")
    if faces.ndim != 2 or faces.shape[1] != 3:
        raise ValueError(f"mesh.faces: expected shape (F, 3), got {faces.shape}")
    return vertices, faces


def _count(n) -> int:
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
        raise TypeError(f"n: expected an int, got {type(n).__name__}")
    if n < 0:
        raise ValueError(f"n: must be >= 0, got {n}")
    return int(n)


def _orthonormal_basis(n: np.ndarray):
    """Two unit tangents completing each unit normal to a right-handed frame (Duff et al. 2017)."""
    sign = np.where(n[:, 2] >= 0, 1.0, -1.0)
    a = -1.0 / (sign + n[:, 2])
    b = n[:, 0] * n[:, 1] * a
    t = np.stack([1.0 + sign * n[:, 0] ** 2 * a, sign * b, -sign * n[:, 0]], axis=1)
    s = np.stack([b, sign + n[:, 1] ** 2 * a, -n[:, 1]], axis=1)
    return t, s


def diffuse_rays(mesh, n: int, seed: int = 0, *, offset: float = 1e-4):
    """n cosine-weighted diffuse bounce rays leaving random points on the surface of ``mesh`` (anything with
    ``vertices`` (V, 3) and ``faces`` (F, 3)): points uniform by area, each on a random side of its triangle
    (scanned and architectural meshes do not agree on which way normals face), moved off the surface along that
    side's normal by ``offset`` times the scene's diagonal. Returns float32 (origins, directions), directions of
    unit length."""
    vertices, faces = _mesh_arrays(mesh)
    n = _count(n)
    rng = np.random.default_rng(seed)
    corners = vertices[faces]
    cross = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    double_area = np.linalg.norm(cross, axis=1)
    if not np.any(double_area > 0):
        raise ValueError("mesh: no triangle has positive area")
    cdf = np.cumsum(double_area)
    tri = np.minimum(np.searchsorted(cdf, rng.uniform(0.0, cdf[-1], n), side="right"), len(faces) - 1)
    r1, r2 = rng.uniform(size=n), rng.uniform(size=n)
    s = np.sqrt(r1)
    b = np.stack([1.0 - s, s * (1.0 - r2), s * r2], axis=1)
    points = np.einsum("nk,nkd->nd", b, corners[tri])
    normal = cross[tri] / double_area[tri, None]
    normal *= np.where(rng.uniform(size=n) < 0.5, -1.0, 1.0)[:, None]

    # Cosine-weighted hemisphere around the normal: a uniform point on the unit disk lifted to the hemisphere.
    u1, u2 = rng.uniform(size=n), 2.0 * np.pi * rng.uniform(size=n)
    radius = np.sqrt(u1)
    tangent, bitangent = _orthonormal_basis(normal)
    directions = (radius * np.cos(u2))[:, None] * tangent + (radius * np.sin(u2))[:, None] * bitangent \
        + np.sqrt(1.0 - u1)[:, None] * normal
    diagonal = float(np.linalg.norm(vertices.max(axis=0) - vertices.min(axis=0)))
    origins = points + normal * (offset * diagonal)
    return origins.astype(np.float32), directions.astype(np.float32)


def box_rays(mesh, n: int, seed: int = 0):
    """n rays with origins uniform in the bounding box of ``mesh`` and directions uniform on the unit sphere.
    Returns float32 (origins, directions)."""
    vertices, _ = _mesh_arrays(mesh)
    n = _count(n)
    rng = np.random.default_rng(seed)
    origins = rng.uniform(vertices.min(axis=0), vertices.max(axis=0), size=(n, 3))
    directions = rng.normal(size=(n, 3))
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    return origins.astype(np.float32), directions.astype(np.float32)
