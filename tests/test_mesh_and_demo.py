"""Mesh loading through trimesh, and the built-in demo scene."""

import gzip

import numpy as np
import pytest

import trbvh
from conftest import SCENES_DIR, load_scene


@pytest.mark.parametrize("name, triangles", [("bunny", 69_451), ("sponza", 66_454), ("sibenik", 73_564),
                                             ("dragon", 871_414)])
def test_shared_scenes_load_with_their_triangle_counts(name, triangles):
    mesh = load_scene(name)
    assert mesh.faces.shape == (triangles, 3) and mesh.faces.dtype == np.int32
    assert mesh.vertices.dtype == np.float32 and mesh.vertices.shape[1] == 3
    assert mesh.faces.max() < mesh.vertices.shape[0]


def test_load_mesh_reads_plain_and_gzipped_ply(tmp_path):
    import trimesh

    box = trimesh.creation.box()
    plain = tmp_path / "box.ply"
    box.export(plain)
    with open(plain, "rb") as src, gzip.open(tmp_path / "box.ply.gz", "wb") as dst:
        dst.write(src.read())
    for path in (plain, tmp_path / "box.ply.gz"):
        mesh = trbvh.load_mesh(path)
        assert mesh.num_triangles == 12


def test_load_mesh_reads_gltf(tmp_path):
    import trimesh

    path = tmp_path / "ico.glb"
    trimesh.creation.icosphere(subdivisions=1).export(path)
    assert trbvh.load_mesh(path).num_triangles == 80


def test_load_mesh_of_missing_file_raises():
    with pytest.raises(FileNotFoundError, match="no such file"):
        trbvh.load_mesh(SCENES_DIR / "no-such-scene.obj")


def test_load_mesh_of_a_malformed_file_raises_value_error_naming_it(tmp_path):
    path = tmp_path / "broken.obj"
    path.write_text("v 1 2\nf 1 2 3 4 5\nnot obj at all\n")  # a vertex of two coordinates
    with pytest.raises(ValueError, match="load_mesh: cannot read .*broken.obj"):
        trbvh.load_mesh(path)


@pytest.mark.parametrize("n", [100, 12_345, 200_000])
def test_demo_scene_has_exactly_the_requested_triangles(n):
    mesh = trbvh.demo_scene(n)
    assert mesh.faces.shape == (n, 3)
    assert mesh.faces.min() >= 0 and mesh.faces.max() < mesh.vertices.shape[0]
    assert np.isfinite(mesh.vertices).all()


def test_demo_scene_mixes_large_and_tiny_triangles():
    mesh = trbvh.demo_scene(100_000)
    tri = mesh.vertices[mesh.faces].astype(np.float64)
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    assert area.max() / np.median(area) > 1e4


def test_demo_scene_is_deterministic():
    a, b = trbvh.demo_scene(5000), trbvh.demo_scene(5000)
    assert np.array_equal(a.vertices, b.vertices) and np.array_equal(a.faces, b.faces)


def test_demo_scene_refuses_bad_sizes():
    with pytest.raises(ValueError, match="triangles"):
        trbvh.demo_scene(10)
    with pytest.raises(TypeError, match="triangles"):
        trbvh.demo_scene(1e5)
    with pytest.raises(ValueError, match=f"triangles: at most {trbvh._core.MAX_TRIANGLES}"):
        trbvh.demo_scene(10**12)  # beyond what a BVH indexes; it would only exhaust memory
