"""Closest-hit and any-hit queries agree with Embree on the shared scenes: 200,000 diffuse bounce rays leaving
the surface and 200,000 random rays inside the scene's box per scene; at most 1 ray in 10,000 may disagree."""

from __future__ import annotations

import numpy as np
import pytest

import trbvh
from conftest import load_scene
from rays import MAX_DISAGREEMENT, EmbreeReference, assert_agrees_with_embree, box_rays, diffuse_rays

SCENES = ["bunny", "sponza", "sibenik", "dragon"]
RAYS_PER_KIND = 200_000
_cache: dict = {}


def scene_setup(name: str):
    """The scene's mesh, its BVH (default builder) and its Embree reference, made once per test session."""
    if name not in _cache:
        mesh = load_scene(name)
        _cache[name] = mesh, trbvh.build(mesh.vertices, mesh.faces), EmbreeReference(mesh.vertices, mesh.faces)
    return _cache[name]


@pytest.mark.parametrize("name", SCENES)
def test_diffuse_rays_agree_with_embree(name):
    mesh, bvh, embree = scene_setup(name)
    origins, directions = diffuse_rays(mesh, RAYS_PER_KIND, seed=1)
    assert_agrees_with_embree(bvh, embree, origins, directions, f"{name}, diffuse rays")


@pytest.mark.parametrize("name", SCENES)
def test_box_rays_agree_with_embree(name):
    mesh, bvh, embree = scene_setup(name)
    origins, directions = box_rays(mesh, RAYS_PER_KIND, seed=2)
    assert_agrees_with_embree(bvh, embree, origins, directions, f"{name}, box rays")


@pytest.mark.parametrize("name", SCENES)
def test_occluded_agrees_with_embree(name):
    """Any hit within a tmax of 0.5 to 1.5 times the distance Embree finds (the scene's diagonal at most for a
    miss), so that about half of the hitting rays stop short of their hit."""
    mesh, bvh, embree = scene_setup(name)
    origins, directions = box_rays(mesh, RAYS_PER_KIND, seed=3)
    t_ref, _ = embree.closest(origins, directions)
    diagonal = float(np.linalg.norm(mesh.vertices.max(axis=0) - mesh.vertices.min(axis=0)))
    rng = np.random.default_rng(4)
    tmax = np.where(np.isfinite(t_ref), t_ref * rng.uniform(0.5, 1.5, RAYS_PER_KIND),
                    rng.uniform(0.0, diagonal, RAYS_PER_KIND)).astype(np.float32)
    ours = bvh.occluded(origins, directions, tmax=tmax)
    theirs = embree.occluded(origins, directions, tmax)
    bad = ours != theirs
    rate = float(bad.mean())
    print(f"{name}, occluded: {int(bad.sum())} of {len(bad)} rays disagree with Embree (rate {rate:.2e}); "
          f"{ours.mean():.1%} occluded")
    assert 0.1 < ours.mean() < 0.9
    assert rate <= MAX_DISAGREEMENT, f"{name}: occluded disagrees with Embree on {int(bad.sum())} rays ({rate:.2e})"


@pytest.mark.parametrize("builder", trbvh.BUILDERS)
def test_every_builders_bvh_agrees_with_embree(builder):
    """Ray queries read the final BVH whatever built it (splitting builders reference triangles repeatedly)."""
    mesh = load_scene("bunny")
    _, _, embree = scene_setup("bunny")
    bvh = trbvh.build(mesh.vertices, mesh.faces, builder=builder)
    origins, directions = diffuse_rays(mesh, 50_000, seed=5)
    assert_agrees_with_embree(bvh, embree, origins, directions, f"bunny, {builder}, diffuse rays")


def test_split_references_agree_with_embree():
    """Pre-split references (§5) leave the hits unchanged."""
    mesh = load_scene("sponza")
    _, _, embree = scene_setup("sponza")
    bvh = trbvh.build(mesh.vertices, mesh.faces, builder="trbvh", split_budget=0.3)
    assert bvh.stats["references"] > mesh.num_triangles
    origins, directions = diffuse_rays(mesh, 50_000, seed=6)
    assert_agrees_with_embree(bvh, embree, origins, directions, "sponza, trbvh with splits, diffuse rays")
