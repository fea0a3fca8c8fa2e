"""trbvh.build() and the Bvh it returns."""

from __future__ import annotations

import numpy as np

from . import _core, _cuda, _cuda_trace, _validate
from .hits import Hits, ray_arrays

BUILDERS = ("trbvh", "lbvh", "sweep_sah", "sbvh")
DEVICES = ("cpu", "cuda")
INVALID_POLICIES = ("raise", "skip")


def _made(ms: float) -> float | None:
    return float(ms) if ms >= 0 else None


class Bvh:
    """A BVH over a triangle mesh.

    The node layout of ``to_numpy()``: depth-first pre-order with node 0 the root; ``bounds`` (N, 2, 3)
    float32 [min, max]; ``children`` (N, 2) int32, -1 for leaves; ``prim_start`` (N,) and ``prim_count``
    (N,) int32 (a leaf's range of ``prim_ids``; 0 count for internal nodes); ``prim_ids`` (R,) int32, the
    triangle of each reference.
    """

    _auto: dict | None = None  # builder="auto": why it chose this builder (stats["auto"])

    def __init__(self, native, vertices: np.ndarray, faces: np.ndarray):
        self._native = native
        self._vertices = vertices
        self._faces = faces

    def sah_cost(self) -> float:
        """Eq. 1 of the paper over the final tree (Ci = 1.2, Cl = 0, Ct = 1 unless configured), / A(root)."""
        return float(self._native.sah_cost())

    @property
    def stats(self) -> dict:
        """nodes, leaves, references, depth, triangles, skipped, builder, and per-stage wall times in ms.

        ``triangles`` counts those the BVH holds; ``skipped`` those left out as invalid (build(invalid="skip")).

        ``times_ms`` holds the build's stages and ``total_ms`` their sum. A build makes the trace copy (the node
        and triangle layout ray queries read) on the first ray query instead, on the device the BVH lives on,
        from the copy of the mesh it kept (stage ``mesh_copy``): ``trace_copy_ms`` is the time that took (wall
        time on the CPU, CUDA events on the GPU), None until then.

        ``references`` counts prim_ids (repeats of one triangle in a leaf merged); ``split_references`` counts
        the references the builder partitioned, triangles plus pre-split pieces (split_budget, paper §5).
        """
        n = self._native
        times = dict(n.stage_ms)
        return {
            "builder": n.builder,
            "triangles": int(n.num_triangles),
            "skipped": int(getattr(n, "num_skipped", 0)),  # a device BVH skips none (build() refuses "skip")
            "nodes": int(n.num_nodes),
            "leaves": int(n.num_leaves),
            "references": int(n.num_references),
            "split_references": int(n.num_split_references),
            "depth": int(n.depth),
            "times_ms": times,
            "total_ms": float(sum(times.values())),
            "trace_copy_ms": _made(getattr(n, "trace_copy_ms", -1.0)),
            **({"auto": self._auto} if self._auto is not None else {}),
        }

    def to_numpy(self) -> dict:
        """The tree as numpy arrays (copies): bounds, children, prim_start, prim_count, prim_ids."""
        return self._native.to_numpy()

    def intersect(self, origins, directions=None, tmin=0.0, tmax=np.inf, *, threads: int | None = None,
                  count_steps: bool = False, device: str | None = None) -> Hits:
        """Closest hit of each ray origin + t·direction with tmin <= t <= tmax (t in units of |direction|).

        origins, directions: (N, 3) arrays; or one (N, 6) array of origin|direction rows as ``origins`` with
        directions None. tmin, tmax: scalars or (N,) arrays. Rays with a NaN or infinite component or a zero
        direction miss. The triangle test is watertight (Woop, Benthin & Wald 2013). threads: None for all.
        count_steps: also return each ray's traversal steps (nodes visited, leaves included) as Hits.steps.
        device: where to trace. None (the default) traces on the GPU when this Bvh was built with device="cuda" or
        the rays are GPU arrays (CuPy, PyTorch, anything with __cuda_array_interface__ or a CUDA __dlpack__), and on
        the CPU otherwise; "cuda" or "cpu" forces one (a Bvh built on the CPU, by any builder, is then uploaded once
        and kept on the GPU too). On the GPU, GPU rays (float32, contiguous rows) are read in place and the Hits
        are arrays of the same library on the GPU (PyTorch for PyTorch rays, else CuPy); numpy rays are uploaded
        and their Hits copied back as numpy. The GPU kernel follows the CPU traversal's order and triangle test, so
        that it gives the CPU's hits (tests/test_gpu_trace.py checks it on a GPU); threads is then unused.
        """
        if not isinstance(count_steps, (bool, np.bool_)):
            raise TypeError(f"count_steps: expected a bool, got {type(count_steps).__name__}")
        nthreads = _validate.threads(threads)
        if _cuda_trace.resolve_device(device, self._native, origins, directions, tmin, tmax) == "cuda":
            return _cuda_trace.intersect(self, origins, directions, tmin, tmax, bool(count_steps))[0]
        o, d, lo, hi = ray_arrays(origins, directions, tmin, tmax)
        return Hits(*_core.intersect(self._native, o, d, lo, hi, nthreads, bool(count_steps)))

    def occluded(self, origins, directions=None, tmin=0.0, tmax=np.inf, *, threads: int | None = None,
                 device: str | None = None):
        """bool (N,): whether each ray hits anything with tmin <= t <= tmax. Arguments, and where it runs, as for
        intersect(); on the GPU with GPU rays the result is a GPU array of the rays' library."""
        nthreads = _validate.threads(threads)
        if _cuda_trace.resolve_device(device, self._native, origins, directions, tmin, tmax) == "cuda":
            return _cuda_trace.occluded(self, origins, directions, tmin, tmax)[0]
        o, d, lo, hi = ray_arrays(origins, directions, tmin, tmax)
        return _core.occluded(self._native, o, d, lo, hi, nthreads)

    def __repr__(self) -> str:
        s = self.stats
        return (f"Bvh(builder={s['builder']!r}, triangles={s['triangles']}, nodes={s['nodes']}, "
                f"sah={self.sah_cost():.3f})")


def build(vertices, faces, *, builder: str = "trbvh", device: str = "cpu", treelet_size: int = 7,
          rounds: int = 3, gamma: int = 7, gamma_growth: int = 2, split_budget: float = 0.0,
          threads: int | None = None, ci: float = 1.2, ct: float = 1.0, sbvh_alpha: float = 1e-5,
          invalid: str = "raise", rays_per_frame: float | None = None) -> Bvh:
    """Build a BVH over a triangle mesh.

    vertices: (V, 3) floating array; faces: (F, 3) integer array of vertex indices.
    builder: one of trbvh.BUILDERS. device: "cpu", or "cuda" for the whole build on the GPU (builders trbvh and
    lbvh; the same arrays as on the CPU, bit for bit; vertices/faces may then be CuPy/PyTorch/DLPack device arrays,
    read in place, and the Bvh stays in device memory until to_numpy()).
    treelet_size, rounds, gamma, gamma_growth: treelet optimization (paper §4; n = 7, 3 rounds, γ = 7 doubled).
    split_budget: β of §5, at most floor(β·F) extra references (their splits follow the LBVH's spatial-median
    planes), for builders lbvh, trbvh and sweep_sah; sbvh, which splits by itself, raises ValueError when it is > 0.
    threads: CPU threads, at most trbvh._core.MAX_THREADS (1024); None for all, OpenMP's count (OMP_NUM_THREADS),
    held to that limit.
    ci, ct: SAH constants of Eq. 1 and 2.
    sbvh_alpha: builder sbvh tries spatial splits where the object split's children overlap by more than
    sbvh_alpha·A(root) (Stich et al. 2009; 1e-5 as in the paper; 1 turns them off).
    invalid: what a triangle with an index out of range or a non-finite corner does: "raise" (ValueError naming
    the first bad row) or "skip" (left out of the BVH and counted in stats["skipped"]; prim ids, and so hits,
    stay the input's triangle indices). CPU only for now.
    builder="auto" with rays_per_frame=K: the builder and split budget the crossover model (paper Fig. 4) says
    give the shortest frame (build + K rays) on this device, from trbvh.calibrate()'s cached calibration or
    built-in defaults; stats["builder"] is the builder chosen and stats["auto"] says why (trbvh.auto).
    """
    if isinstance(builder, str) and builder == "auto":
        from .auto import build_auto

        return build_auto(vertices, faces, rays_per_frame, device=device, treelet_size=treelet_size, rounds=rounds,
                          gamma=gamma, gamma_growth=gamma_growth, split_budget=split_budget, threads=threads, ci=ci,
                          ct=ct, sbvh_alpha=sbvh_alpha, invalid=invalid)
    if rays_per_frame is not None:
        raise ValueError("rays_per_frame: only used with builder='auto'")
    if not isinstance(builder, str):
        raise TypeError(f"builder: expected a str, got {type(builder).__name__}")
    if builder not in BUILDERS:
        raise ValueError(f"builder: unknown builder {builder!r} (available: {', '.join(BUILDERS)}, or 'auto')")
    if device not in DEVICES:
        raise ValueError(f"device: unknown device {device!r} (available: {', '.join(map(repr, DEVICES))})")
    if invalid not in INVALID_POLICIES:
        raise ValueError(f"invalid: unknown policy {invalid!r} (available: {', '.join(map(repr, INVALID_POLICIES))})")
    treelet_size, rounds, gamma, gamma_growth = (_validate.integer(name, x) for name, x in (
        ("treelet_size", treelet_size), ("rounds", rounds), ("gamma", gamma), ("gamma_growth", gamma_growth)))
    split_budget, sbvh_alpha, ci, ct = (_validate.real(name, x) for name, x in (
        ("split_budget", split_budget), ("sbvh_alpha", sbvh_alpha), ("ci", ci), ("ct", ct)))
    nthreads = _validate.threads(threads)  # checked on either device; the CUDA build runs no CPU threads
    if device == "cuda":
        if invalid == "skip":
            raise ValueError("invalid: 'skip' is not supported with device='cuda' yet; use device='cpu', or clean "
                             "the mesh first")
        native, v, f = _cuda.build(vertices, faces, builder=builder, treelet_size=treelet_size, rounds=rounds,
                                   gamma=gamma, gamma_growth=gamma_growth, split_budget=split_budget, ci=ci, ct=ct)
        return Bvh(native, v, f)
    v = _validate.vertices(vertices)
    f = _validate.faces(faces, v.shape[0], skip_invalid=invalid == "skip")
    native = _core.build(v, f, builder, treelet_size, rounds, gamma, gamma_growth, split_budget, sbvh_alpha, ci, ct,
                         nthreads, invalid)
    return Bvh(native, v, f)
