"""Shared fixtures: the real scenes of ../shared/scenes (skipped with the reason when absent) and small meshes."""

from __future__ import annotations

import os
import threading
from pathlib import Path

import numpy as np
import pytest

import trbvh

SCENES_DIR = Path(os.environ.get("TRBVH_SCENES", Path(__file__).resolve().parents[1].parent / "shared" / "scenes"))
SCENE_FILES = {
    "bunny": "bunny.obj",
    "sponza": "sponza.obj",
    "sibenik": "sibenik.obj",
    "dragon": "dragon.ply.gz",
}
_cache: dict = {}


def load_scene(name: str) -> trbvh.Mesh:
    """A shared scene by name, loaded once per test session; skips the test when the file is absent."""
    path = SCENES_DIR / SCENE_FILES[name]
    if not path.is_file():
        pytest.skip(f"scene {name} not found at {path} (the shared scenes live in ../shared/scenes)")
    if name not in _cache:
        _cache[name] = trbvh.load_mesh(path)
    return _cache[name]


@pytest.fixture(params=list(SCENE_FILES))
def scene(request) -> tuple[str, trbvh.Mesh]:
    """Each shared scene in turn, as (name, mesh)."""
    return request.param, load_scene(request.param)


def random_mesh(num_triangles: int, seed: int = 0, spread: float = 10.0, size: float = 1.0):
    """Independent random triangles: vertices (3F, 3) float32, faces (F, 3) int32."""
    rng = np.random.default_rng(seed)
    centers = rng.uniform(-spread, spread, size=(num_triangles, 1, 3))
    corners = centers + rng.normal(scale=size, size=(num_triangles, 3, 3))
    vertices = corners.reshape(-1, 3).astype(np.float32)
    faces = np.arange(3 * num_triangles, dtype=np.int32).reshape(-1, 3)
    return vertices, faces


def all_at_once(count: int, call) -> list:
    """The results of call() on `count` threads released together by a barrier, in thread order."""
    results = [None] * count
    start = threading.Barrier(count)

    def run(i):
        start.wait()
        results[i] = call()

    workers = [threading.Thread(target=run, args=(i,)) for i in range(count)]
    for w in workers:
        w.start()
    for w in workers:
        w.join()
    return results


class HostPointer:
    """A host numpy array exposed through __cuda_array_interface__, as if it were device memory: what a GPU entry
    point must refuse by inspecting the address rather than trusting the interface."""

    def __init__(self, a: np.ndarray):
        self._a = a
        self.__cuda_array_interface__ = {"shape": a.shape, "typestr": a.dtype.str, "data": (a.ctypes.data, False),
                                         "strides": None, "version": 3}
