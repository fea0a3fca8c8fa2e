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


def _cosine_hemisphere(normal: np.ndarray, rng) -> np.ndarray:
    """Cosine-weighted directions around unit normals: a uniform point on the unit disk lifted to the hemisphere."""
    n = normal.shape[0]
    u1, u2 = rng.uniform(size=n), 2.0 * np.pi * rng.uniform(size=n)
    radius = np.sqrt(u1)
    tangent, bitangent = _orthonormal_basis(normal)
    return (radius * np.cos(u2))[:, None] * tangent + (radius * np.sin(u2))[:, None] * bitangent \
        + np.sqrt(1.0 - u1)[:, None] * normal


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
    directions = _cosine_hemisphere(normal, rng)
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


# Viewpoints and camera-driven diffuse rays: the measurement of the paper's §6, "averages over a scene-dependent
# number of viewpoints" (two or three for individual objects, four or five for simple architecture) of diffuse
# inter-reflection rays, which depend much less on the viewpoint than primary rays do.

SCENE_KINDS = ("object", "interior")
_PROBE_POINTS = 256
_PROBE_DIRECTIONS = 48


def _sphere_directions(n: int) -> np.ndarray:
    """n unit directions spread evenly over the sphere (a Fibonacci spiral)."""
    i = np.arange(n) + 0.5
    z = 1.0 - 2.0 * i / n
    phi = np.pi * (1.0 + 5.0 ** 0.5) * i
    r = np.sqrt(1.0 - z * z)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def _tracer(mesh, bvh):
    if bvh is not None:
        return bvh
    from .bvh import build

    return build(mesh.vertices, mesh.faces, builder="lbvh")


def _probe(mesh, bvh, seed: int):
    """Probe points in the inner part of the scene's box and the distance to the geometry along a fixed set of
    directions from each ((P, D), inf where a ray escapes)."""
    vertices, _ = _mesh_arrays(mesh)
    lo, hi = vertices.min(axis=0), vertices.max(axis=0)
    rng = np.random.default_rng(seed)
    points = lo + (hi - lo) * rng.uniform(0.15, 0.85, size=(_PROBE_POINTS, 3))
    dirs = _sphere_directions(_PROBE_DIRECTIONS)
    origins = np.repeat(points, len(dirs), axis=0)
    hits = _tracer(mesh, bvh).intersect(origins, np.tile(dirs, (len(points), 1)))
    return points, dirs, hits.t.reshape(len(points), len(dirs)).astype(np.float64), float(np.linalg.norm(hi - lo))


def scene_kind(mesh, *, bvh=None, seed: int = 0) -> str:
    """"interior" when most points of the inner part of the scene's box are enclosed by geometry (from the
    median probe point, rays hit in at least 90% of directions: architecture, seen from within), else "object"
    (a scanned object or an open scene, seen from around it). On the shared scenes the median is 1.0 for sponza,
    0.98 for sibenik, 0.55 for bunny and 0.48 for dragon. bvh: any BVH of the mesh for the probe rays (an LBVH
    is built if None)."""
    _, _, dist, _ = _probe(mesh, bvh, seed)
    return "interior" if float(np.median(np.isfinite(dist).mean(axis=1))) >= 0.9 else "object"


def _object_viewpoints(vertices: np.ndarray, count: int) -> list:
    from .camera import frame_camera

    return [frame_camera(vertices, azimuth=30.0 + 360.0 * k / count, elevation=20.0, fov=45.0)
            for k in range(count)]


def _interior_viewpoints(mesh, bvh, count: int, seed: int) -> list:
    """Eyes at probe points that see much geometry nearby and far (misses count as nothing seen), not close to
    a wall, spread by farthest-point selection among the best quarter; each looks along its longest free
    line of sight, preferring near-horizontal ones."""
    from .camera import Camera, guess_up

    vertices, _ = _mesh_arrays(mesh)
    points, dirs, dist, diagonal = _probe(mesh, bvh, seed)
    seen = np.where(np.isfinite(dist), np.minimum(dist, diagonal), 0.0)
    score = seen.mean(axis=1)
    score[dist.min(axis=1) < 0.02 * diagonal] = -1.0
    pool = np.argsort(-score, kind="stable")[:max(count, len(points) // 4)]
    chosen = [int(pool[0])]
    while len(chosen) < min(count, len(pool)):
        gap = np.min(np.linalg.norm(points[pool][:, None, :] - points[chosen][None, :, :], axis=2), axis=1)
        chosen.append(int(pool[int(np.argmax(gap))]))
    up = np.asarray(guess_up(vertices))
    level = 1.0 - 0.5 * np.abs(dirs @ up)
    cameras = []
    for p in chosen:
        look = dirs[int(np.argmax(seen[p] * level))]
        cameras.append(Camera(tuple(points[p]), tuple(points[p] + look * diagonal * 0.1), tuple(up), 60.0))
    return cameras


def viewpoints(mesh, count: int | None = None, *, kind: str = "auto", bvh=None, seed: int = 0) -> list:
    """Camera viewpoints for measuring a scene as §6 does: for an "object", ``count`` (default 3) cameras around
    it at 20 degrees elevation, each framing the whole object; for an "interior", ``count`` (default 5) cameras
    inside the scene's box in open, enclosed places, spread apart (see _interior_viewpoints). kind "auto" asks
    scene_kind(). bvh: any BVH of the mesh for the probe rays (an LBVH is built if None). Returns Cameras."""
    if kind not in SCENE_KINDS + ("auto",):
        raise ValueError(f"kind: expected 'auto', 'object' or 'interior', got {kind!r}")
    bvh = _tracer(mesh, bvh)
    if kind == "auto":
        kind = scene_kind(mesh, bvh=bvh, seed=seed)
    vertices, _ = _mesh_arrays(mesh)
    if count is None:
        count = 3 if kind == "object" else 5
    count = _count(count)
    if count == 0:
        raise ValueError("count: must be >= 1")
    if kind == "object":
        return _object_viewpoints(vertices, count)
    return _interior_viewpoints(mesh, bvh, count, seed)


def camera_diffuse_rays(bvh, mesh, camera, n: int, seed: int = 0, *, offset: float = 1e-4):
    """n diffuse inter-reflection rays seen from ``camera``: primary rays through jittered pixels of a 4:3 image
    in image order, their closest hits in ``bvh`` (a BVH of ``mesh``), and from each hit a cosine-weighted bounce
    ray around the triangle's normal turned towards the camera ray, leaving ``offset`` times the scene's diagonal
    off the surface. The image is sized for about n hits (frames are added until n are found). Returns float32
    (origins, directions) in the order of their pixels; ValueError if the camera sees no geometry."""
    vertices, faces = _mesh_arrays(mesh)
    n = _count(n)
    rng = np.random.default_rng(seed)
    diagonal = float(np.linalg.norm(vertices.max(axis=0) - vertices.min(axis=0)))
    points, normals = [], []
    found, hit_rate, frame = 0, 1.0, 0
    while found < n:
        pixels = max(1024, int((n - found) / hit_rate * 1.1))
        height = max(1, int(round((pixels * 3 / 4) ** 0.5)))
        width = max(1, -(-pixels // height))
        o, d = camera.rays(width, height, jitter_seed=seed * 1000 + frame)
        hits = bvh.intersect(o, d)
        hit = hits.hit
        if frame == 0 and not hit.any():
            raise ValueError("camera: sees no geometry (no primary ray hits the mesh)")
        hit_rate = max(float(hit.mean()), 1e-3)
        corners = vertices[faces[hits.prim[hit]]]
        normal = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
        length = np.linalg.norm(normal, axis=1, keepdims=True)
        normal = np.divide(normal, length, out=np.zeros_like(normal), where=length > 0)
        dir_hit = d[hit].astype(np.float64)
        normal *= np.where(np.einsum("nd,nd->n", normal, dir_hit) > 0, -1.0, 1.0)[:, None]
        degenerate = length[:, 0] == 0  # zero-area triangles: leave back along the camera ray
        normal[degenerate] = -dir_hit[degenerate]
        points.append(o[hit].astype(np.float64) + hits.t[hit, None].astype(np.float64) * dir_hit)
        normals.append(normal)
        found += int(hit.sum())
        frame += 1
    points, normals = np.concatenate(points)[:n], np.concatenate(normals)[:n]
    directions = _cosine_hemisphere(normals, rng)
    origins = points + normals * (offset * diagonal)
    return origins.astype(np.float32), directions.astype(np.float32)
