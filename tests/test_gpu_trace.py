"""Ray queries on the GPU (cuda/device_trace.hpp): every ray gets the CPU traversal's answer (same triangle, t within
1e-6 relative, same steps) for every builder's BVH on every shared scene, whether the BVH was built on the CPU and
uploaded or built on the GPU and traced in place; GPU rays (CuPy, PyTorch, __cuda_array_interface__, DLPack) are
read in place and give GPU hits; a device build makes its trace copy at its first query, from the mesh as it was at
build time; bad input is refused with a clear error."""

from __future__ import annotations

import numpy as np
import pytest

import trbvh
from conftest import SCENE_FILES, HostPointer, all_at_once, load_scene, random_mesh
from rays import nested_triangle_chain
from trbvh.rays import diffuse_rays

pytestmark = pytest.mark.skipif(not trbvh.cuda_available(),
                                reason="no CUDA device visible (or trbvh built without CUDA): GPU tests skipped")
cp = pytest.importorskip("cupy", reason="CuPy is needed for GPU ray arrays")

BUILDS = {
    "lbvh": dict(builder="lbvh"),
    "trbvh": dict(builder="trbvh"),
    "trbvh_split": dict(builder="trbvh", split_budget=0.3),
    "sweep_sah": dict(builder="sweep_sah"),
    "sbvh": dict(builder="sbvh"),
}
GPU_BUILDS = ("lbvh", "trbvh", "trbvh_split")
NUM_RAYS = 100_000
_bvhs: dict = {}
_rays: dict = {}


def cpu_bvh(scene: str, config: str) -> trbvh.Bvh:
    if (scene, config) not in _bvhs:
        mesh = load_scene(scene)
        _bvhs[scene, config] = trbvh.build(mesh.vertices, mesh.faces, **BUILDS[config])
    return _bvhs[scene, config]


def rays(scene: str):
    if scene not in _rays:
        _rays[scene] = diffuse_rays(load_scene(scene), NUM_RAYS, seed=5)
    return _rays[scene]


def host(a) -> np.ndarray:
    if hasattr(a, "get"):
        return a.get()
    if type(a).__module__.split(".")[0] == "torch":
        return a.cpu().numpy()
    return np.asarray(a)


def assert_same_hits(gpu: trbvh.Hits, cpu: trbvh.Hits, what: str = "") -> None:
    prim, t, u, v = host(gpu.prim), host(gpu.t), host(gpu.u), host(gpu.v)
    differ = np.flatnonzero(prim != cpu.prim)
    assert differ.size == 0, f"{what}: {differ.size} rays hit another triangle, first {differ[:5]}"
    hit = cpu.prim >= 0
    np.testing.assert_allclose(t[hit], cpu.t[hit], rtol=1e-6, err_msg=what)
    assert np.all(np.isposinf(t[~hit])), what
    np.testing.assert_allclose(u, cpu.u, rtol=1e-6, atol=1e-7, err_msg=what)
    np.testing.assert_allclose(v, cpu.v, rtol=1e-6, atol=1e-7, err_msg=what)


@pytest.mark.parametrize("config", list(BUILDS))
@pytest.mark.parametrize("scene", list(SCENE_FILES))
def test_gpu_hits_equal_cpu_hits_for_every_builder(scene, config):
    bvh = cpu_bvh(scene, config)
    o, d = rays(scene)
    cpu = bvh.intersect(o, d, device="cpu")
    gpu = bvh.intersect(o, d, device="cuda")
    assert isinstance(gpu.t, np.ndarray) and gpu.t.dtype == np.float32 and gpu.prim.dtype == np.int32
    assert_same_hits(gpu, cpu, f"{scene}, {config}")
    # Any hit within half the nearest distance (never) and within twice it (always, for the rays that hit).
    tmax = np.where(cpu.prim >= 0, cpu.t * 0.5, 1.0).astype(np.float32)
    assert np.array_equal(bvh.occluded(o, d, tmax=tmax, device="cuda"), bvh.occluded(o, d, tmax=tmax, device="cpu"))
    assert np.array_equal(bvh.occluded(o, d, device="cuda"), cpu.prim >= 0)


@pytest.mark.parametrize("config", GPU_BUILDS)
@pytest.mark.parametrize("scene", list(SCENE_FILES))
def test_a_device_built_bvh_is_traced_in_place(scene, config):
    mesh = load_scene(scene)
    bvh = trbvh.build(cp.asarray(mesh.vertices), cp.asarray(mesh.faces), device="cuda", **BUILDS[config])
    o, d = rays(scene)
    cpu = cpu_bvh(scene, config).intersect(o, d, device="cpu", count_steps=True)
    gpu = bvh.intersect(cp.asarray(o), cp.asarray(d), count_steps=True)
    assert isinstance(gpu.t, cp.ndarray) and isinstance(gpu.prim, cp.ndarray) and isinstance(gpu.steps, cp.ndarray)
    assert_same_hits(gpu, cpu, f"{scene}, {config}, device build")
    # The same tree visited in the same order: the same steps for every ray.
    assert np.array_equal(host(gpu.steps), cpu.steps)
    assert np.array_equal(host(bvh.occluded(cp.asarray(o), cp.asarray(d))), cpu.prim >= 0)


def test_an_uploaded_bvh_counts_the_cpus_steps_and_is_uploaded_once():
    bvh = cpu_bvh("sibenik", "sbvh")
    o, d = rays("sibenik")
    cpu = bvh.intersect(o, d, device="cpu", count_steps=True)
    gpu = bvh.intersect(o, d, device="cuda", count_steps=True)
    trace = bvh._gpu_trace
    assert np.array_equal(gpu.steps, cpu.steps)
    bvh.intersect(o[:10], d[:10], device="cuda")
    assert bvh._gpu_trace is trace


def test_gpu_rays_on_a_cpu_built_bvh_trace_on_the_gpu_by_default():
    bvh = cpu_bvh("bunny", "sweep_sah")
    o, d = rays("bunny")
    hits = bvh.intersect(cp.asarray(o), cp.asarray(d))
    assert isinstance(hits.t, cp.ndarray)
    assert_same_hits(hits, bvh.intersect(o, d), "bunny, CuPy rays")


def test_one_strided_ray_array_and_interval_arrays_are_read_in_place():
    bvh = cpu_bvh("sponza", "trbvh")
    o, d = rays("sponza")
    rng = np.random.default_rng(2)
    tmin = rng.uniform(0, 0.05, len(o)).astype(np.float32)
    tmax = rng.uniform(0.05, 2.0, len(o)).astype(np.float32)
    # (N, 8) rows with the ray in the first 6 columns: a row stride of 8 floats, read without a copy.
    padded = cp.zeros((len(o), 8), cp.float32)
    padded[:, :3], padded[:, 3:6] = cp.asarray(o), cp.asarray(d)
    gpu = bvh.intersect(padded[:, :6], None, tmin=cp.asarray(tmin), tmax=cp.asarray(tmax))
    assert_same_hits(gpu, bvh.intersect(np.hstack([o, d]), None, tmin=tmin, tmax=tmax), "sponza, (N, 6) rays")
    got = bvh.occluded(padded[:, :6], None, tmin=cp.asarray(tmin), tmax=cp.asarray(tmax))
    assert np.array_equal(host(got), bvh.occluded(o, d, tmin=tmin, tmax=tmax))


def test_rays_through_the_interface_or_dlpack_alone():
    from test_cuda_inputs import DeviceOnly, DLPackOnly

    bvh = cpu_bvh("bunny", "lbvh")
    o, d = rays("bunny")
    cpu = bvh.intersect(o, d)
    assert_same_hits(bvh.intersect(DeviceOnly(cp.asarray(o)), DeviceOnly(cp.asarray(d))), cpu, "interface only")
    assert_same_hits(bvh.intersect(DLPackOnly(cp.asarray(o)), DLPackOnly(cp.asarray(d))), cpu, "DLPack only")


def test_pytorch_rays_give_pytorch_hits():
    torch = pytest.importorskip("torch")
    if not torch.cuda.is_available():
        pytest.skip("PyTorch sees no GPU")
    bvh = cpu_bvh("bunny", "trbvh")
    o, d = rays("bunny")
    hits = bvh.intersect(torch.from_numpy(o).cuda(), torch.from_numpy(d).cuda())
    assert isinstance(hits.t, torch.Tensor) and hits.t.is_cuda and hits.prim.dtype == torch.int32
    assert_same_hits(hits, bvh.intersect(o, d), "PyTorch rays")
    occ = bvh.occluded(torch.from_numpy(o).cuda(), torch.from_numpy(d).cuda())
    assert occ.dtype == torch.bool and np.array_equal(host(occ), bvh.occluded(o, d))


def test_zero_dimensional_gpu_intervals_hold_for_every_ray():
    bvh = cpu_bvh("sponza", "trbvh")
    o, d = rays("sponza")
    gpu = bvh.intersect(cp.asarray(o), cp.asarray(d), tmin=cp.asarray(np.float32(0.02)),
                        tmax=cp.asarray(np.float32(5.0)))
    assert_same_hits(gpu, bvh.intersect(o, d, tmin=0.02, tmax=5.0), "0-d tmin and tmax")


def test_a_pytorch_tensor_that_requires_grad_is_refused_with_a_type_error():
    torch = pytest.importorskip("torch")
    if not torch.cuda.is_available():
        pytest.skip("PyTorch sees no GPU")
    bvh = cpu_bvh("bunny", "trbvh")
    o, d = (torch.from_numpy(a).cuda() for a in rays("bunny"))
    with pytest.raises(TypeError, match="origins: "):
        bvh.intersect(o.requires_grad_(), d)
    assert_same_hits(bvh.intersect(o.detach(), d), bvh.intersect(*rays("bunny")), "after detach()")


def test_invalid_rays_miss_as_on_the_cpu():
    v, f = random_mesh(2000, seed=4)
    bvh = trbvh.build(v, f)
    o = np.zeros((6, 3), np.float32)
    d = np.float32([[1, 0, 0], [np.nan, 0, 0], [0, 0, 0], [np.inf, 1, 0], [0, 1, 0], [0, 0, 1]])
    tmin = np.float32([0, 0, 0, 0, 2, 0])
    tmax = np.float32([np.inf, np.inf, np.inf, np.inf, 1, np.nan])
    cpu = bvh.intersect(o, d, tmin=tmin, tmax=tmax, count_steps=True)
    gpu = bvh.intersect(cp.asarray(o), cp.asarray(d), tmin=cp.asarray(tmin), tmax=cp.asarray(tmax), count_steps=True)
    assert_same_hits(gpu, cpu, "invalid rays")
    assert np.array_equal(host(gpu.steps), cpu.steps) and np.all(cpu.steps[1:4] == 0)


def test_empty_batches_empty_trees_and_single_leaves():
    bvh = cpu_bvh("bunny", "trbvh")
    none = bvh.intersect(cp.zeros((0, 3), cp.float32), cp.zeros((0, 3), cp.float32))
    assert len(none) == 0 and isinstance(none.t, cp.ndarray)
    assert len(bvh.intersect(np.zeros((0, 3), np.float32), np.zeros((0, 3), np.float32), device="cuda")) == 0
    o, d = np.float32([[0.2, 0.2, 1]] * 3), np.float32([[0, 0, -1]] * 3)
    for device_build in (False, True):
        kw = dict(device="cuda") if device_build else {}
        empty = trbvh.build(np.zeros((0, 3), np.float32), np.zeros((0, 3), np.int32), **kw)
        hits = empty.intersect(o, d, device="cuda")
        assert np.all(hits.prim == -1) and np.all(np.isposinf(hits.t))
        one = trbvh.build(np.float32([[0, 0, 0], [1, 0, 0], [0, 1, 0]]), np.int32([[0, 1, 2]]), **kw)
        hits = one.intersect(o, d, device="cuda")
        assert np.all(hits.prim == 0) and np.allclose(hits.t, 1.0)


def test_a_tree_deeper_than_the_local_stack_is_traced():
    """Nested triangles (rays.nested_triangle_chain, as in test_trace_api) make a chain deeper than the 64 entries a
    thread keeps in local memory: the kernel then keeps its stacks in device memory."""
    vertices, faces, o, d = nested_triangle_chain()
    large = len(o) - 4
    deep = 0
    for kw in (dict(builder="trbvh"), dict(builder="sweep_sah"), dict(builder="trbvh", device="cuda")):
        bvh = trbvh.build(vertices, faces, **kw)
        if bvh.stats["depth"] <= 64:
            continue
        deep += 1
        cpu = trbvh.build(vertices, faces, builder=kw["builder"]).intersect(o, d, count_steps=True)
        gpu = bvh.intersect(o, d, device="cuda", count_steps=True)
        assert_same_hits(gpu, cpu, f"deep tree, {kw}")
        assert np.array_equal(gpu.steps, cpu.steps) and gpu.hit[:large].all()
    if deep == 0:
        pytest.skip("no builder made a tree deeper than 64 of this mesh")


def test_a_device_built_bvh_keeps_the_geometry_it_was_built_from():
    v, f = random_mesh(5000, seed=9)
    dv = cp.asarray(v)
    bvh = trbvh.build(dv, cp.asarray(f), device="cuda")
    o, d = diffuse_rays(trbvh.Mesh(v, f), 20_000, seed=1)
    expected = trbvh.build(v, f).intersect(o, d)
    dv[:] = 0
    assert_same_hits(bvh.intersect(o, d), expected, "after the input changed")


def test_a_device_build_makes_its_trace_copy_at_the_first_query_and_times_it():
    v, f = random_mesh(2000, seed=21)
    for mesh in ((v, f), (cp.asarray(v), cp.asarray(f))):
        bvh = trbvh.build(*mesh, device="cuda")
        assert bvh.stats["trace_copy_ms"] is None
        assert "trace_copy" not in bvh.stats["times_ms"] and "mesh_copy" in bvh.stats["times_ms"]
        o, d = diffuse_rays(trbvh.Mesh(v, f), 5000, seed=2)
        assert_same_hits(bvh.intersect(o, d), trbvh.build(v, f).intersect(o, d), "first query")
        assert bvh.stats["trace_copy_ms"] >= 0


def test_a_device_build_made_from_host_arrays_keeps_its_upload():
    v, f = random_mesh(3000, seed=22)
    o, d = diffuse_rays(trbvh.Mesh(v, f), 10_000, seed=3)
    expected = trbvh.build(v, f).intersect(o, d)
    bvh = trbvh.build(v, f, device="cuda")
    v[:] = 0  # the host arrays change before the first query
    f[:] = 0
    assert_same_hits(bvh.intersect(o, d), expected, "after the host input changed")


def test_first_gpu_query_from_several_threads_at_once():
    v, f = random_mesh(4000, seed=23)
    o, d = diffuse_rays(trbvh.Mesh(v, f), 20_000, seed=4)
    expected = trbvh.build(v, f).intersect(o, d)
    bvh = trbvh.build(cp.asarray(v), cp.asarray(f), device="cuda")
    for r in all_at_once(4, lambda: bvh.intersect(o, d)):
        assert_same_hits(r, expected, "a first query among several")


def test_bad_gpu_rays_are_refused_with_clear_errors():
    bvh = cpu_bvh("bunny", "trbvh")
    o, d = (cp.asarray(a) for a in rays("bunny"))
    with pytest.raises(TypeError, match="origins: a GPU array must have dtype float32"):
        bvh.intersect(o.astype(cp.float64), d)
    with pytest.raises(ValueError, match=r"directions: expected shape \(N, 3\)"):
        bvh.intersect(o, d[:, :2])
    with pytest.raises(ValueError, match="directions: 5 rows"):
        bvh.intersect(o[:4], d[:5])
    with pytest.raises(ValueError, match="must be contiguous"):
        bvh.intersect(cp.asfortranarray(o), d)
    with pytest.raises(TypeError, match="both on the GPU or both on the host"):
        bvh.intersect(o, d.get())
    with pytest.raises(TypeError, match="tmax: with rays on the GPU"):
        bvh.intersect(o, d, tmax=np.ones(len(o), np.float32))
    with pytest.raises(ValueError, match=r"tmin: expected a scalar or shape"):
        bvh.intersect(o, d, tmin=cp.zeros(3, cp.float32))
    with pytest.raises(TypeError, match="device='cpu': the rays are GPU arrays"):
        bvh.intersect(o, d, device="cpu")
    gpu_bvh = trbvh.build(cp.asarray(load_scene("bunny").vertices), cp.asarray(load_scene("bunny").faces),
                          device="cuda")
    with pytest.raises(ValueError, match="lives on the GPU"):
        gpu_bvh.intersect(o.get(), d.get(), device="cpu")
    with pytest.raises(ValueError, match="unknown device"):
        gpu_bvh.occluded(o, d, device="gpu")
    with pytest.raises(ValueError, match=r"rays: expected shape \(N, 6\)"):
        bvh.intersect(o, None)


def test_host_memory_posing_as_device_rays_is_refused_and_the_process_goes_on():
    bvh = cpu_bvh("bunny", "trbvh")
    o, d = rays("bunny")
    with pytest.raises(ValueError, match="rays.origins: the address is host memory"):
        bvh.intersect(HostPointer(o), cp.asarray(d))
    with pytest.raises(ValueError, match="rays.directions: the address is host memory"):
        bvh.occluded(cp.asarray(o), HostPointer(d))
    assert_same_hits(bvh.intersect(cp.asarray(o), cp.asarray(d)), bvh.intersect(o, d), "after the refusals")
