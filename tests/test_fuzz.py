"""Fuzzing build + intersect (hypothesis): small random meshes on a coarse lattice, so that degenerate triangles
(repeated corners, collinear corners), duplicate vertices and duplicate triangles are common, at scales from
1e-15 to 1e15 and offsets up to a million times the scale; every builder always gives a valid BVH and the closest
hits Embree gives on random rays. Where Embree's answer differs (its float32 arithmetic overflows at the largest
scales, or a ray grazes an edge), and on a few rays of every example, the hit must be the exact one, found in
integer arithmetic. Derandomized: the same examples on every run."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import trbvh
from bvh_checks import assert_valid_bvh
from rays import EmbreeReference

CONFIGS = [
    dict(builder="lbvh"),
    dict(builder="trbvh"),
    dict(builder="trbvh", split_budget=0.5),
    dict(builder="lbvh", split_budget=1.0),
    dict(builder="sweep_sah"),
    dict(builder="sbvh"),
]
RAYS = 64
#: Rays of each example checked in exact arithmetic whatever Embree says.
EXACT_RAYS = 16

fuzz = settings(max_examples=120, derandomize=True, deadline=None, database=None,
                suppress_health_check=[HealthCheck.too_slow])


@st.composite
def meshes(draw):
    """(vertices float32 (V, 3), faces int32 (F, 3), seed): lattice points in [-3, 3]^3, optionally jittered by up
    to a quarter step, times 10^e, plus an offset of 0 to 10^6 lattice extents."""
    num_vertices = draw(st.integers(1, 24))
    lattice = draw(st.lists(st.tuples(*[st.integers(-3, 3)] * 3), min_size=num_vertices, max_size=num_vertices))
    num_faces = draw(st.integers(0, 40))
    faces = draw(st.lists(st.tuples(*[st.integers(0, num_vertices - 1)] * 3), min_size=num_faces,
                          max_size=num_faces))
    exponent = draw(st.integers(-15, 15))
    offset = draw(st.sampled_from([0.0, 1.0, -7.5, 1e3, 1e6]))
    jitter = draw(st.sampled_from([0.0, 0.25]))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    points = np.array(lattice, dtype=np.float64) + jitter * rng.uniform(-1, 1, size=(num_vertices, 3))
    vertices = ((points + offset * 6.0) * 10.0**exponent).astype(np.float32)
    return vertices, np.array(faces, dtype=np.int32).reshape(-1, 3), seed


def fuzz_rays(vertices: np.ndarray, seed: int):
    """RAYS rays: origins in the mesh's box grown by half its size (plus a step where it is flat), directions
    uniform on the sphere, a quarter of them along an axis."""
    rng = np.random.default_rng(seed + 1)
    lo, hi = vertices.min(axis=0).astype(np.float64), vertices.max(axis=0).astype(np.float64)
    grow = 0.5 * (hi - lo) + 1e-3 * np.abs(hi - lo).max() + 1e-30
    origins = rng.uniform(lo - grow, hi + grow, size=(RAYS, 3))
    directions = rng.normal(size=(RAYS, 3))
    axis = rng.integers(0, 3, size=RAYS // 4)
    directions[: RAYS // 4] = 0.0
    directions[np.arange(RAYS // 4), axis] = rng.choice([-1.0, 1.0], size=RAYS // 4)
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    return origins.astype(np.float32), directions.astype(np.float32)


#: Barycentric margin within which a ray grazes an edge: hit or miss may go either way there in float32.
EDGE = 1e-5


def _exact(a) -> np.ndarray:
    """float32 values as exact Python ints (object array): every float32 is an integer multiple of 2^-149."""
    return np.array([int(x * 2.0**149) for x in np.asarray(a, dtype=np.float64).ravel()],
                    dtype=object).reshape(np.shape(a))


def _cross(x, y):
    return np.stack([x[..., 1] * y[..., 2] - x[..., 2] * y[..., 1], x[..., 2] * y[..., 0] - x[..., 0] * y[..., 2],
                     x[..., 0] * y[..., 1] - x[..., 1] * y[..., 0]], axis=-1)


def _exact_plane_hits(origin, direction, vertices, faces):
    """(t, smallest barycentric, |cos| of the angle between ray and normal) of the ray with each non-degenerate
    triangle's plane, exactly (Cramer's rule in integer arithmetic over the float32 inputs, one common scale
    cancelling out), rounded to floats."""
    corners = _exact(vertices)[faces]
    o, d = _exact(origin), _exact(direction)
    e1, e2, s = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0], o - corners[:, 0]
    p, q = _cross(d[None], e2), _cross(s, e1)
    det = (p * e1).sum(axis=1)
    u_num, v_num, t_num = (s * p).sum(axis=1), (d[None] * q).sum(axis=1), (e2 * q).sum(axis=1)
    n = _cross(e1, e2)
    size = [float(math.isqrt(nn)) * float(math.isqrt(int((d * d).sum()))) for nn in (n * n).sum(axis=1)]
    return [(t_num[k] / det[k], min(u_num[k] / det[k], v_num[k] / det[k], (det[k] - u_num[k] - v_num[k]) / det[k]),
             abs(float(det[k])) / size[k]) for k in range(len(faces)) if det[k] != 0]


def assert_exact_answer(t: float, origin, direction, vertices, faces, scale: float) -> None:
    """`t` (inf for a miss) is the exact closest hit, where grazed edges may count either way: it equals the distance
    of a hit at most EDGE outside its triangle with no hit more than EDGE inside nearer, or it is a miss and no ray
    passes more than EDGE inside a triangle."""
    def tol(x, cos):  # float32 rounding of the scene, amplified where the ray grazes the plane
        return (1e-4 * abs(x) + 1e-6 * scale) / max(cos, 1e-3)
    hits = [(th, m, c) for th, m, c in _exact_plane_hits(origin, direction, vertices, faces)
            if th >= -tol(th, c) and m >= -EDGE]
    firm = [th + tol(th, c) for th, m, c in hits if m >= EDGE and th >= tol(th, c)]
    if not np.isfinite(t):
        assert not firm, f"missed an exact hit (t at most {min(firm)})"
        return
    assert any(abs(t - th) <= tol(th, c) for th, _, c in hits), f"t = {t} is no exact hit ({sorted(hits)})"
    assert not firm or t <= min(firm), f"t = {t}, but the exact closest hit is at most at {min(firm)}"


@pytest.mark.parametrize("config", CONFIGS, ids=lambda c: "_".join(f"{v}" for v in c.values()))
@fuzz
@given(mesh=meshes())
def test_random_small_meshes_give_a_valid_bvh_and_embrees_hits(config, mesh):
    vertices, faces, seed = mesh
    # One thread: the meshes are tiny, and what is fuzzed is the geometry (thread counts give identical arrays,
    # as tests/test_lbvh.py and others check); two threads' parallel regions only add their start-up time.
    bvh = trbvh.build(vertices, faces, **config, threads=1)
    splits = config["builder"] == "sbvh" or "split_budget" in config
    assert_valid_bvh(bvh.to_numpy(), vertices, faces, allow_duplicates=splits)
    if len(faces) == 0:
        return
    origins, directions = fuzz_rays(vertices, seed)
    hits = bvh.intersect(origins, directions, threads=1)
    t_ref, _ = EmbreeReference(vertices, faces).closest(origins, directions)
    scale = float(np.abs(vertices).max())
    with np.errstate(invalid="ignore"):
        differ = (hits.hit != np.isfinite(t_ref)) | (hits.hit & ~(np.abs(hits.t - t_ref) <= 1e-4 * t_ref + 1e-6 * scale))
    differ[:EXACT_RAYS] = True  # a few rays are checked exactly even where both agree: both could be wrong
    for ray in np.flatnonzero(differ):
        assert_exact_answer(float(hits.t[ray]), origins[ray], directions[ray], vertices, faces, scale)
    assert np.array_equal(bvh.occluded(origins, directions, threads=1), hits.hit)
