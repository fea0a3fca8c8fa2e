"""Bad input gives a clear exception naming the array and the problem; convertible input is converted."""

import os
import subprocess
import sys

import numpy as np
import pytest

import trbvh
from conftest import random_mesh

TRI_V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], dtype=np.float32)
TRI_F = np.array([[0, 1, 2], [1, 3, 2]], dtype=np.int32)


def arrays_equal(a, b):
    return all(np.array_equal(a[k], b[k]) for k in a)


@pytest.mark.parametrize("dtype", [np.float16, np.float64, np.int16, np.uint8])
def test_vertex_dtypes_that_convert_are_converted(dtype):
    ref = trbvh.build(TRI_V, TRI_F).to_numpy()
    assert arrays_equal(trbvh.build(TRI_V.astype(dtype), TRI_F).to_numpy(), ref)


@pytest.mark.parametrize("dtype", [np.uint32, np.int64, np.uint64, np.int16, np.uint8])
def test_face_dtypes_that_convert_are_converted(dtype):
    ref = trbvh.build(TRI_V, TRI_F).to_numpy()
    assert arrays_equal(trbvh.build(TRI_V, TRI_F.astype(dtype)).to_numpy(), ref)


def test_non_contiguous_and_view_inputs_are_accepted():
    v, f = random_mesh(100, seed=1)
    ref = trbvh.build(v, f).to_numpy()
    v_strided = np.asfortranarray(v)
    f_view = np.concatenate([f, f], axis=1)[:, :3]
    assert arrays_equal(trbvh.build(v_strided, f_view).to_numpy(), ref)


@pytest.mark.parametrize("bad", [np.int64, np.complex64, np.bool_, object])
def test_vertex_dtype_that_does_not_convert_raises_type_error(bad):
    with pytest.raises(TypeError, match="vertices"):
        trbvh.build(TRI_V.astype(bad), TRI_F)


@pytest.mark.parametrize("bad", [np.float32, np.float64, np.bool_])
def test_non_integer_faces_raise_type_error(bad):
    with pytest.raises(TypeError, match="faces"):
        trbvh.build(TRI_V, TRI_F.astype(bad))


@pytest.mark.parametrize("shape", [(4,), (4, 2), (4, 4), (2, 2, 3)])
def test_wrong_vertex_shape_raises_value_error(shape):
    with pytest.raises(ValueError, match=r"vertices: expected shape \(V, 3\)"):
        trbvh.build(np.zeros(shape, np.float32), TRI_F)


@pytest.mark.parametrize("shape", [(6,), (2, 2), (2, 4)])
def test_wrong_face_shape_raises_value_error(shape):
    with pytest.raises(ValueError, match=r"faces: expected shape \(F, 3\)"):
        trbvh.build(TRI_V, np.zeros(shape, np.int32))


@pytest.mark.parametrize("dtype", [np.int32, np.int64])
def test_negative_index_names_the_first_bad_row(dtype):
    f = TRI_F.astype(dtype).copy()
    f[1, 2] = -1
    with pytest.raises(ValueError, match="faces: row 1 has negative index -1"):
        trbvh.build(TRI_V, f)


@pytest.mark.parametrize("dtype", [np.int32, np.uint32, np.int64])
def test_out_of_range_index_names_the_first_bad_row(dtype):
    f = np.repeat(TRI_F, 5, axis=0).astype(dtype)
    f[7, 0] = 4
    f[9, 1] = 100
    with pytest.raises(ValueError, match="faces: row 7 has index 4 out of range for 4 vertices"):
        trbvh.build(TRI_V, f)


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_non_finite_vertex_names_the_first_bad_row(value):
    v = np.repeat(TRI_V, 3, axis=0)
    f = np.arange(12, dtype=np.int32).reshape(4, 3)
    v[5, 1] = value
    v[9, 0] = value
    with pytest.raises(ValueError, match="vertices: row 5 is not finite"):
        trbvh.build(v, f)


def test_float64_vertex_overflowing_float32_is_reported_not_finite():
    v = TRI_V.astype(np.float64)
    v[2, 2] = 1e300
    with pytest.raises(ValueError, match="vertices: row 2 is not finite"):
        trbvh.build(v, TRI_F)


def test_unreferenced_vertices_are_allowed():
    v = np.concatenate([TRI_V, np.zeros((10, 3), np.float32)])
    trbvh.build(v, TRI_F)


def test_ragged_input_raises_type_error():
    with pytest.raises((TypeError, ValueError), match="vertices"):
        trbvh.build([[0, 0, 0], [1, 0]], TRI_F)


@pytest.mark.parametrize("kw, err, msg", [
    ({"builder": "octree"}, ValueError, "builder: unknown builder 'octree'"),
    ({"builder": 3}, TypeError, "builder"),
    ({"device": "tpu"}, ValueError, "device"),
    ({"threads": 0}, ValueError, "threads"),
    ({"threads": 1.5}, TypeError, "threads"),
    ({"threads": 10**6}, ValueError, "threads: must be at most 1024"),  # OpenMP would try to start them all
    ({"treelet_size": 7.5}, TypeError, "treelet_size: expected an int"),
    ({"treelet_size": True}, TypeError, "treelet_size: expected an int"),
    ({"rounds": "3"}, TypeError, "rounds: expected an int"),
    ({"gamma_growth": 2**40}, ValueError, "gamma_growth: 1099511627776 is out of range"),
    ({"split_budget": "0.3"}, TypeError, "split_budget: expected a number"),
    ({"ci": None}, TypeError, "ci: expected a number"),
    ({"ci": -1.0}, ValueError, "ci"),
    ({"ct": float("nan")}, ValueError, "ct"),
])
def test_bad_parameters_are_refused(kw, err, msg):
    with pytest.raises(err, match=msg):
        trbvh.build(TRI_V, TRI_F, **kw)


def test_omp_num_threads_beyond_the_limit_is_held_to_it():
    """threads=None takes OpenMP's count, which OMP_NUM_THREADS sets: a huge one runs MAX_THREADS, not a crash."""
    script = ("import numpy as np, trbvh; v = np.random.default_rng(0).random((300, 3)).astype(np.float32); "
              "f = np.random.default_rng(1).integers(0, 300, (200, 3)).astype(np.int32); "
              "b = trbvh.build(v, f, split_budget=0.3); h = b.intersect(np.zeros((8, 3), np.float32), "
              "np.ones((8, 3), np.float32)); print(b.stats['triangles'], int(h.hit.sum()))")
    env = dict(os.environ, OMP_NUM_THREADS="100000")
    r = subprocess.run([sys.executable, "-c", script], env=env, capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split()[0] == "200"
