"""The trace copy made on the first ray query: stats before and after, the mesh arrays freed or changed after
build(), the first query made from several Python threads at once, an invalid triangle skipped."""

from __future__ import annotations

import numpy as np

import trbvh
from conftest import all_at_once, random_mesh
from rays import box_rays, brute_force_closest, disagreements


def test_trace_copy_made_by_the_first_query_and_timed():
    vertices, faces = random_mesh(300, seed=11)
    bvh = trbvh.build(vertices, faces, builder="lbvh")
    assert bvh.stats["trace_copy_ms"] is None
    assert "trace_copy" not in bvh.stats["times_ms"] and "mesh_copy" in bvh.stats["times_ms"]
    bvh.occluded(np.zeros((1, 3), np.float32), np.ones((1, 3), np.float32))
    assert bvh.stats["trace_copy_ms"] >= 0


def test_queries_read_the_mesh_as_it_was_at_build_time():
    vertices, faces = random_mesh(400, seed=12)
    mesh = trbvh.Mesh(vertices.copy(), faces.copy())
    origins, directions = box_rays(mesh, 2000, seed=13)
    bvh = trbvh.build(vertices, faces, builder="trbvh")
    vertices[:] = 0.0  # the caller's arrays change (or are freed) before the first query
    faces[:] = 0
    hits = bvh.intersect(origins, directions)
    t_ref, prim_ref = brute_force_closest(mesh.vertices, mesh.faces, origins, directions)
    assert 0.2 < np.isfinite(t_ref).mean()
    assert not disagreements(hits.t, t_ref).any()
    hit = np.isfinite(t_ref)
    assert (hits.prim[hit] == prim_ref[hit]).mean() > 0.99


def test_first_query_from_several_threads_at_once():
    vertices, faces = random_mesh(3000, seed=14)
    origins, directions = box_rays(trbvh.Mesh(vertices, faces), 5000, seed=15)
    expected = trbvh.build(vertices, faces, builder="lbvh").intersect(origins, directions)
    bvh = trbvh.build(vertices, faces, builder="lbvh")
    for r in all_at_once(6, lambda: bvh.intersect(origins, directions, threads=1)):
        np.testing.assert_array_equal(r.t, expected.t)
        np.testing.assert_array_equal(r.prim, expected.prim)


def test_skipped_triangles_keep_input_ids_in_hits():
    vertices, faces = random_mesh(200, seed=16)
    vertices = np.concatenate([vertices, [[np.nan, 0.0, 0.0]]]).astype(np.float32)
    faces = faces.copy()
    faces[5] = [len(vertices) - 1, 0, 1]  # a non-finite corner: left out
    bvh = trbvh.build(vertices, faces, invalid="skip")
    assert bvh.stats["skipped"] == 1
    keep = np.arange(len(faces)) != 5
    origins, directions = box_rays(trbvh.Mesh(vertices[:-1], faces[keep]), 2000, seed=17)
    hits = bvh.intersect(origins, directions)
    t_ref, prim_ref = brute_force_closest(vertices, faces[keep], origins, directions)
    assert not disagreements(hits.t, t_ref).any()
    hit = np.isfinite(t_ref)
    ids = np.flatnonzero(keep)
    assert (hits.prim[hit] == ids[prim_ref[hit]]).mean() > 0.99
