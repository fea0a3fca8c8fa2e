"""device="cuda" inputs and failures: device arrays (CuPy, PyTorch, __cuda_array_interface__, DLPack) read in
place without a host copy, bad device input refused with the CPU's messages, CUDA failures as Python
exceptions (out of memory as MemoryError) after which the process keeps building."""

from __future__ import annotations

import numpy as np
import pytest

import trbvh
from conftest import HostPointer, random_mesh

pytestmark = pytest.mark.skipif(not trbvh.cuda_available(),
                                reason="no CUDA device visible (or trbvh built without CUDA): GPU tests skipped")
cp = pytest.importorskip("cupy", reason="CuPy is needed for device-array inputs")


class DeviceOnly:
    """Exposes a device array through __cuda_array_interface__ alone: no __array__, no .get(), so nothing can
    copy it to the host; only a reader of the device address can build from it."""

    def __init__(self, array):
        self._array = array
        self.__cuda_array_interface__ = array.__cuda_array_interface__


class DLPackOnly:
    """Exposes a device array through __dlpack__ / __dlpack_device__ alone."""

    def __init__(self, array):
        self._array = array

    def __dlpack__(self, stream=None):
        return self._array.__dlpack__(stream=stream)

    def __dlpack_device__(self):
        return self._array.__dlpack_device__()


def arrays_equal(a: dict, b: dict) -> bool:
    return all(np.array_equal(a[k].view(np.uint32) if a[k].dtype == np.float32 else a[k],
                              b[k].view(np.uint32) if b[k].dtype == np.float32 else b[k]) for k in b)


@pytest.fixture(scope="module")
def mesh():
    return trbvh.demo_scene(30_000)


def test_cupy_input_builds_the_same_tree_as_numpy_input(mesh):
    host = trbvh.build(mesh.vertices, mesh.faces, device="cuda").to_numpy()
    dev = trbvh.build(cp.asarray(mesh.vertices), cp.asarray(mesh.faces), device="cuda").to_numpy()
    assert arrays_equal(dev, host)


def test_device_arrays_are_read_in_place_without_a_host_copy(mesh):
    v, f = DeviceOnly(cp.asarray(mesh.vertices)), DeviceOnly(cp.asarray(mesh.faces))
    bvh = trbvh.build(v, f, device="cuda")
    assert arrays_equal(bvh.to_numpy(), trbvh.build(mesh.vertices, mesh.faces).to_numpy())


def test_dlpack_input_builds_the_same_tree(mesh):
    v, f = DLPackOnly(cp.asarray(mesh.vertices)), DLPackOnly(cp.asarray(mesh.faces))
    assert arrays_equal(trbvh.build(v, f, device="cuda").to_numpy(), trbvh.build(mesh.vertices, mesh.faces).to_numpy())


def test_uint32_device_faces_are_accepted(mesh):
    f = cp.asarray(mesh.faces.astype(np.uint32))
    got = trbvh.build(cp.asarray(mesh.vertices), f, device="cuda").to_numpy()
    assert arrays_equal(got, trbvh.build(mesh.vertices, mesh.faces).to_numpy())


def test_torch_cuda_tensors_are_read_in_place(mesh):
    torch = pytest.importorskip("torch", reason="PyTorch not installed")
    v = torch.from_numpy(mesh.vertices).cuda()
    f = torch.from_numpy(mesh.faces).cuda()
    got = trbvh.build(v, f, device="cuda").to_numpy()
    assert arrays_equal(got, trbvh.build(mesh.vertices, mesh.faces).to_numpy())


def test_input_written_on_another_stream_is_waited_for(mesh):
    stream = cp.cuda.Stream(non_blocking=True)
    with stream:
        v = cp.asarray(mesh.vertices) * 2 - 1
        f = cp.asarray(mesh.faces)
        got = trbvh.build(v, f, device="cuda").to_numpy()
    assert arrays_equal(got, trbvh.build(mesh.vertices * 2 - 1, mesh.faces).to_numpy())


@pytest.mark.parametrize("vertices, faces, error, match", [
    (lambda v: v.astype(cp.float64), lambda f: f, TypeError, "vertices: a device array must have dtype float32"),
    (lambda v: v, lambda f: f.astype(cp.int64), TypeError, "faces: a device array must have dtype int32 or uint32"),
    (lambda v: v[:, :2], lambda f: f, ValueError, r"vertices: expected shape \(V, 3\)"),
    (lambda v: cp.asfortranarray(v), lambda f: f, ValueError, "vertices: a device array must be C-contiguous"),
])
def test_bad_device_arrays_are_refused_by_name(mesh, vertices, faces, error, match):
    with pytest.raises(error, match=match):
        trbvh.build(vertices(cp.asarray(mesh.vertices)), faces(cp.asarray(mesh.faces)), device="cuda")


def test_mixing_host_and_device_arrays_is_refused(mesh):
    with pytest.raises(TypeError, match="both on the GPU or both on the host"):
        trbvh.build(cp.asarray(mesh.vertices), mesh.faces, device="cuda")


def cpu_message(vertices, faces) -> str:
    with pytest.raises(ValueError) as info:
        trbvh.build(vertices, faces)
    return str(info.value)


@pytest.mark.parametrize("budget", [0.0, 0.3])  # the pre-split reads the mesh before the check's verdict is known
@pytest.mark.parametrize("bad", ["nan_vertex", "inf_vertex", "index_too_large", "negative_index"])
def test_bad_device_values_give_the_cpu_message(bad, budget):
    v, f = random_mesh(500, seed=2)
    if bad == "nan_vertex":
        v[123, 1] = np.nan
    elif bad == "inf_vertex":
        v[7, 2] = -np.inf
    elif bad == "index_too_large":
        f[321, 2] = v.shape[0] + 5
    else:
        f[44, 0] = -3
    expected = cpu_message(v, f) if bad != "negative_index" else "faces: row 44 has negative index -3"
    with pytest.raises(ValueError) as info:
        trbvh.build(cp.asarray(v), cp.asarray(f), device="cuda", split_budget=budget)
    assert str(info.value) == expected
    good_v, good_f = random_mesh(500, seed=3)
    assert trbvh.build(cp.asarray(good_v), cp.asarray(good_f), device="cuda", split_budget=budget).sah_cost() > 0


def test_host_memory_posing_as_device_memory_is_refused_and_the_process_goes_on():
    v, f = random_mesh(100)
    with pytest.raises(ValueError, match="host memory"):
        trbvh.build(HostPointer(v), HostPointer(f), device="cuda")
    assert trbvh.build(v, f, device="cuda").to_numpy()["prim_ids"].size == 100


def test_out_of_device_memory_raises_memory_error_and_later_builds_work():
    v, f = random_mesh(2_000_000, seed=9)
    dv, df = cp.asarray(v), cp.asarray(f)
    trbvh.build(dv[:3000], df[:1000], device="cuda", split_budget=0.1)  # every kernel loaded beforehand
    need = trbvh.build(dv, df, device="cuda")._native.peak_device_bytes
    trbvh._core.cuda_release_memory()
    cp.get_default_memory_pool().free_all_blocks()
    free, _ = cp.cuda.runtime.memGetInfo()
    hog = cp.cuda.alloc(free - need // 2)  # leaves half of what the build needs
    try:
        with pytest.raises(MemoryError, match="CUDA out of memory"):
            trbvh.build(dv, df, device="cuda")
    finally:
        del hog
        cp.get_default_memory_pool().free_all_blocks()
    bvh = trbvh.build(dv, df, device="cuda", builder="lbvh")
    assert arrays_equal(bvh.to_numpy(), trbvh.build(v, f, builder="lbvh").to_numpy())


def test_bvh_keeps_device_inputs_alive_and_reports_its_peak_memory(mesh):
    bvh = trbvh.build(cp.asarray(mesh.vertices), cp.asarray(mesh.faces), device="cuda")
    assert 0 < bvh._native.peak_device_bytes < 400 * mesh.num_triangles
