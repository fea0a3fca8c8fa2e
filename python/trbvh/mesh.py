"""Mesh loading through trimesh."""

from __future__ import annotations

import gzip
import io
import os
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Mesh:
    """A triangle mesh: vertices (V, 3) float32 and faces (F, 3) int32."""

    vertices: np.ndarray
    faces: np.ndarray

    @property
    def num_triangles(self) -> int:
        return int(self.faces.shape[0])


def load_mesh(path) -> Mesh:
    """Load a triangle mesh (OBJ, PLY, gzipped PLY, glTF/GLB, STL, ...) with trimesh; materials are skipped
    and scenes are flattened into one mesh."""
    import trimesh

    path = os.fspath(path)
    if not os.path.isfile(path):
        raise FileNotFoundError(f"load_mesh: no such file: {path}")
    kwargs = dict(force="mesh", process=False, skip_materials=True)
    try:
        if path.endswith(".gz"):
            inner = os.path.splitext(path[:-3])[1].lstrip(".").lower()
            with gzip.open(path, "rb") as fh:
                data = fh.read()
            mesh = trimesh.load(io.BytesIO(data), file_type=inner, **kwargs)
        else:
            mesh = trimesh.load(path, **kwargs)
        vertices = np.ascontiguousarray(mesh.vertices, dtype=np.float32)
        faces = np.ascontiguousarray(mesh.faces, dtype=np.int32)
    except Exception as exc:  # trimesh's parsers raise whatever their input makes them (IndexError, KeyError, ...)
        raise ValueError(f"load_mesh: cannot read {path} as a triangle mesh ({type(exc).__name__}: {exc})") from exc
    if faces.size == 0:
        faces = faces.reshape(0, 3)
    return Mesh(vertices, faces)
