"""A pinhole camera for primary rays (benchmark viewpoints and `trbvh render`), and a camera framing a mesh."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

AXES = {"x": (1.0, 0.0, 0.0), "y": (0.0, 1.0, 0.0), "z": (0.0, 0.0, 1.0)}


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _positive_int(name: str, value) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name}: expected an int, got {type(value).__name__}")
    if value <= 0:
        raise ValueError(f"{name}: must be positive, got {value}")
    return int(value)


@dataclass(frozen=True)
class Camera:
    """A pinhole camera at ``eye`` looking at ``target``, the world's ``up`` direction kept upright in the
    image, and a vertical field of view ``fov`` in degrees."""

    eye: tuple[float, float, float]
    target: tuple[float, float, float]
    up: tuple[float, float, float] = AXES["y"]
    fov: float = 60.0

    def __post_init__(self):
        for name in ("eye", "target", "up"):
            v = np.asarray(getattr(self, name), dtype=np.float64)
            if v.shape != (3,) or not np.all(np.isfinite(v)):
                raise ValueError(f"camera.{name}: expected 3 finite numbers, got {getattr(self, name)!r}")
            object.__setattr__(self, name, tuple(float(c) for c in v))
        if not (isinstance(self.fov, (int, float)) and 0.0 < self.fov < 180.0):
            raise ValueError(f"camera.fov: expected degrees in (0, 180), got {self.fov!r}")
        if np.linalg.norm(np.subtract(self.target, self.eye)) == 0.0:
            raise ValueError("camera: eye and target coincide")

    def basis(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Unit (forward, right, up) vectors of the image plane. When the view is parallel to ``up``, another
        world axis stands in for it."""
        forward = _unit(np.subtract(self.target, self.eye))
        up = np.asarray(self.up, dtype=np.float64)
        if np.linalg.norm(np.cross(forward, up)) < 1e-6 * np.linalg.norm(up):
            up = np.eye(3)[int(np.argmin(np.abs(forward)))]
        right = _unit(np.cross(forward, up))
        return forward, right, np.cross(right, forward)

    def rays(self, width: int, height: int, *, jitter_seed: int | None = None):
        """One primary ray per pixel in image order (rows top to bottom, each left to right) through the pixel
        centres, or through a random point of each pixel with ``jitter_seed``. Returns float32 (origins,
        directions), directions of unit length."""
        width = _positive_int("width", width)
        height = _positive_int("height", height)
        forward, right, up = self.basis()
        if jitter_seed is None:
            dx = dy = np.full(width * height, 0.5)
        else:
            rng = np.random.default_rng(jitter_seed)
            dx, dy = rng.uniform(size=width * height), rng.uniform(size=width * height)
        rows, cols = np.divmod(np.arange(width * height), width)
        half_h = math.tan(math.radians(self.fov) / 2.0)
        half_w = half_h * width / height
        sx = (2.0 * (cols + dx) / width - 1.0) * half_w
        sy = (1.0 - 2.0 * (rows + dy) / height) * half_h
        directions = forward[None, :] + sx[:, None] * right[None, :] + sy[:, None] * up[None, :]
        directions /= np.linalg.norm(directions, axis=1, keepdims=True)
        origins = np.broadcast_to(np.asarray(self.eye), directions.shape)
        return np.ascontiguousarray(origins, dtype=np.float32), directions.astype(np.float32)


def guess_up(vertices: np.ndarray) -> tuple[float, float, float]:
    """The world's up axis: z for a scene much flatter in z than across (a town on its ground plane), else y,
    the usual convention of OBJ and PLY files."""
    extent = np.ptp(np.asarray(vertices, dtype=np.float64), axis=0)
    return AXES["z"] if extent[2] < 0.5 * min(extent[0], extent[1]) else AXES["y"]


def sky_up(bvh, vertices: np.ndarray, *, points: int = 128, directions: int = 64, seed: int = 0):
    """The up axis of an interior open to the sky (an atrium, a courtyard): rays from points inside the scene's
    box escape mostly through the opening, so when their mean escaping direction lies along one world axis by at
    least 0.5, pointing up that axis, that axis is returned; else None (closed, or open all around)."""
    v = np.asarray(vertices, dtype=np.float64)
    lo, hi = v.min(axis=0), v.max(axis=0)
    rng = np.random.default_rng(seed)
    origins = np.repeat(lo + (hi - lo) * rng.uniform(0.15, 0.85, size=(points, 3)), directions, axis=0)
    d = rng.normal(size=(points * directions, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    escaped = ~bvh.intersect(origins, d).hit
    if not escaped.any():
        return None
    mean = d[escaped].mean(axis=0)
    axis = int(np.argmax(np.abs(mean)))
    return tuple(float(c) for c in np.eye(3)[axis]) if mean[axis] >= 0.5 else None


def frame_camera(vertices: np.ndarray, *, azimuth: float = 35.0, elevation: float = 25.0, up=None,
                 fov: float = 40.0) -> Camera:
    """A camera looking at the centre of the bounding box from ``azimuth`` degrees around the up axis and
    ``elevation`` degrees above the horizontal, just far enough for the bounding sphere to fill the view."""
    v = np.asarray(vertices, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != 3 or v.shape[0] == 0:
        raise ValueError(f"vertices: expected shape (V, 3) with V > 0, got {v.shape}")
    if up is None:
        up = guess_up(v)
    up_axis = int(np.argmax(np.abs(up)))
    a, b = [k for k in range(3) if k != up_axis]
    lo, hi = v.min(axis=0), v.max(axis=0)
    center = (lo + hi) / 2.0
    radius = max(float(np.linalg.norm(hi - lo)) / 2.0, 1e-30)
    az, el = math.radians(azimuth), math.radians(elevation)
    direction = np.zeros(3)
    direction[a] = math.cos(el) * math.cos(az)
    direction[b] = math.cos(el) * math.sin(az)
    direction[up_axis] = math.sin(el)
    distance = radius / math.sin(math.radians(fov) / 2.0)
    return Camera(tuple(center + distance * direction), tuple(center), tuple(float(c) for c in up), fov)
