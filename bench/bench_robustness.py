"""Robustness, after Embree's verify suite: what each hostile case gives (measured here, in this run), and what rays
that must miss (NaN or infinite components, zero directions) cost beside normal rays. Writes bench/out/robustness.md.

Cost: time per ray of a batch of diffuse rays (trbvh.rays.diffuse_rays) on a shared scene, and of the same batch
with every ray spoilt one way, or half of them spoilt at random; medians of --repeats runs after a warm-up, the
batches taking turns, ratios to the normal batch of the same run, 1 thread and all threads. The issue asks for
< 2.5× the time per normal ray.

Cases: each builder configuration (lbvh, trbvh, trbvh with split_budget 0.3, sweep_sah, sbvh) where it applies;
"valid" is tests/bvh_checks.assert_valid_bvh (every node reached once, children inside parents, each triangle in a
leaf whose box holds it); Embree (embreex) answers the same rays over the same triangles. tests/test_robustness.py and
tests/test_fuzz.py hold the same cases as tests.
Usage: python bench/bench_robustness.py [--repeats 7] [--rays 300000] [--scene sponza] [--no-big]
Takes about 1.5 minutes on 2 cores (the 16.8M-triangle case about 15 s of it, and about 5 GiB at peak).
"""

from __future__ import annotations

import argparse
import gc
import resource
import statistics
import sys
import time

import numpy as np

import trbvh
from common import ROOT, available_scenes, load, median_time, table, write_report

sys.path.insert(0, str(ROOT / "tests"))
from bvh_checks import assert_valid_bvh  # noqa: E402
from garbage_meshes import garbage  # noqa: E402

CONFIGS = {
    "lbvh": dict(builder="lbvh"),
    "trbvh": dict(builder="trbvh"),
    "trbvh β=0.3": dict(builder="trbvh", split_budget=0.3),
    "sweep_sah": dict(builder="sweep_sah"),
    "sbvh": dict(builder="sbvh"),
}
BIG_GRID = 2900  # 2·2900² = 16,820,000 triangles > 2^24


def splits(config: str) -> bool:
    return config in ("sbvh", "trbvh β=0.3")


def embree_closest(vertices, faces, origins, directions) -> np.ndarray:
    from embreex import mesh_construction, rtcore_scene

    scene = rtcore_scene.EmbreeScene()
    mesh_construction.TriangleMesh(scene, np.ascontiguousarray(vertices, np.float32),
                                   np.ascontiguousarray(faces, np.int32))
    out = scene.run(origins, directions, output=1)
    return np.where(out["primID"] >= 0, out["tfar"], np.float32(np.inf)).astype(np.float32)


def differing(t, t_ref, scale: float) -> int:
    """Rays where one side hits and the other misses, or distances differ beyond float32 rounding of the scene."""
    hit, hit_ref = np.isfinite(t), np.isfinite(t_ref)
    both = hit & hit_ref
    far = np.abs(t[both] - t_ref[both]) > 1e-4 * t_ref[both] + 1e-6 * scale
    return int((hit != hit_ref).sum() + far.sum())


def is_valid(bvh, vertices, faces, config: str) -> bool:
    try:
        assert_valid_bvh(bvh.to_numpy(), vertices, faces, allow_duplicates=splits(config))
        return True
    except AssertionError:
        return False


def random_soup(n: int, seed: int, offset=0.0):
    rng = np.random.default_rng(seed)
    corners = rng.uniform(-10, 10, size=(n, 1, 3)) + rng.normal(size=(n, 3, 3))
    vertices = (corners.reshape(-1, 3) + np.asarray(offset, np.float64)).astype(np.float32)
    return vertices, np.arange(3 * n, dtype=np.int32).reshape(-1, 3)


def kept_rows(vertices, faces) -> np.ndarray:
    ok = np.all((faces >= 0) & (faces < len(vertices)), axis=1)
    ok[ok] = np.isfinite(vertices[faces[ok]]).reshape(-1, 9).all(axis=1)
    return ok


def box_rays(vertices, n: int, seed: int):
    return trbvh.rays.box_rays(trbvh.Mesh(vertices, np.zeros((0, 3), np.int32)), n, seed=seed)


def over_configs(fn) -> str:
    """fn(config) -> (ok, text) for every configuration; one line: all passing, or which failed and why."""
    results = {name: fn(name) for name in CONFIGS}
    failed = [f"{name}: {text}" for name, (ok, text) in results.items() if not ok]
    texts = sorted({text for ok, text in results.values() if ok})
    if failed:
        return "**FAILED** " + "; ".join(failed)
    return f"all {len(CONFIGS)} configurations: " + " / ".join(texts)


# --- the cases ------------------------------------------------------------------------------------------------------

def case_garbage_raise() -> list[list[str]]:
    vertices, faces = garbage(3000, 3000, seed=1)
    rows = []
    for what, v, f in (("garbage vertices (random bits), invalid='raise'", vertices,
                        np.random.default_rng(2).integers(0, 3000, size=(3000, 3)).astype(np.int32)),
                       ("garbage indices (random int32), invalid='raise'", random_soup(1000, 3)[0], faces)):
        try:
            trbvh.build(v, f)
            rows.append([what, "**no error raised**"])
        except ValueError as exc:
            rows.append([what, f"ValueError: `{str(exc)[:70]}`"])
    return rows


def case_garbage_skip() -> list[list[str]]:
    vertices, faces = garbage(4000, 4000, seed=5)
    kept = kept_rows(vertices, faces)

    def pure(config):
        bvh = trbvh.build(vertices, faces, invalid="skip", **CONFIGS[config])
        ids = np.flatnonzero(kept)
        local = np.full(len(faces), -1, np.int32)
        local[ids] = np.arange(len(ids), dtype=np.int32)
        arrays = bvh.to_numpy()
        try:
            assert np.array_equal(np.unique(arrays["prim_ids"]), ids)
            assert_valid_bvh({**arrays, "prim_ids": local[arrays["prim_ids"]]}, vertices, faces[kept],
                             allow_duplicates=splits(config))
        except AssertionError as exc:
            return False, f"invalid BVH ({exc})"
        ok = bvh.stats["skipped"] == int((~kept).sum())
        return ok, f"stats['skipped'] = {bvh.stats['skipped']} (of {len(faces)}), valid BVH over the other " \
                   f"{bvh.stats['triangles']}"

    good_v, good_f = random_soup(3000, seed=6)
    bad_v, bad_f = garbage(1500, 1500, seed=7, exponents=(124, 131))
    mixed_v = np.concatenate([good_v, bad_v])
    bad_f = np.where(bad_f >= 0, bad_f + len(good_v), bad_f)
    bad_f[::3, 0] = np.random.default_rng(8).integers(0, len(good_v), size=len(bad_f[::3]))
    mixed_f = np.concatenate([good_f, bad_f])
    mixed_kept = kept_rows(mixed_v, mixed_f)
    origins, directions = box_rays(good_v, 20_000, seed=9)
    t_ref = embree_closest(mixed_v, mixed_f[mixed_kept], origins, directions)
    scale = float(np.abs(mixed_v[mixed_f[mixed_kept]]).max())

    def mixed(config):
        bvh = trbvh.build(mixed_v, mixed_f, invalid="skip", **CONFIGS[config])
        hits = bvh.intersect(origins, directions)
        n = differing(hits.t, t_ref, scale)
        ok = n <= 2 and bool(np.all(mixed_kept[hits.prim[hits.hit]]))
        return ok, f"{int((~mixed_kept).sum())} skipped; {n} of {len(origins):,} rays differ from Embree over the " \
                   f"kept triangles, none hit a skipped one"

    return [["garbage geometry, invalid='skip' (random bits, random indices)", over_configs(pure)],
            ["a mesh with garbage rows interleaved, invalid='skip'", over_configs(mixed)]]


def case_bad_rays() -> list[list[str]]:
    vertices, faces = random_soup(2000, seed=10)
    origins, directions = box_rays(vertices, 6000, seed=11)
    o, d = origins.copy(), directions.copy()
    kind = np.arange(len(o)) % 7
    for k, value in enumerate((np.nan, np.inf, -np.inf)):
        o[kind == k, k] = value
        d[kind == 3 + k, k] = value
    d[kind == 6] = 0.0

    def run(config):
        bvh = trbvh.build(vertices, faces, **CONFIGS[config])
        hits = bvh.intersect(o, d)
        ok = not hits.hit.any() and not bvh.occluded(o, d).any()
        return ok, f"{int((~hits.hit).sum()):,} of {len(o):,} miss (intersect and occluded)"

    return [["rays with a NaN/±Inf origin or direction component, or a zero direction", over_configs(run)]]


def case_copies() -> list[list[str]]:
    vertices = np.float32([[0, 0, 0], [1, 0, 0], [0, 1, 0]])
    faces = np.zeros((100_000, 3), np.int32) + np.int32([0, 1, 2])

    def run(config):
        bvh = trbvh.build(vertices, faces, **CONFIGS[config])
        hits = bvh.intersect(np.float32([[0.2, 0.3, 2], [0.6, 0.6, 2]]), np.float32([[0, 0, -1], [0, 0, -1]]))
        ok = is_valid(bvh, vertices, faces, config) and hits.t.tolist() == [2.0, np.inf]
        return ok, f"valid BVH, right hits (leaves: {bvh.stats['leaves']})"

    return [["100,000 copies of one triangle", over_configs(run)]]


def case_equal_centroids() -> list[list[str]]:
    rng = np.random.default_rng(12)
    corners = rng.normal(size=(20_000, 3, 3)) * rng.uniform(1e-3, 1.0, size=(20_000, 1, 1))
    corners -= corners.mean(axis=1, keepdims=True)
    vertices = (corners + 5.0).reshape(-1, 3).astype(np.float32)
    faces = np.arange(len(vertices), dtype=np.int32).reshape(-1, 3)
    return [["20,000 triangles with one common centroid", agreement_with_embree(vertices, faces, seed=13)]]


def agreement_with_embree(vertices, faces, seed: int) -> str:
    """Every configuration's validity and closest hits of 10,000 box rays against Embree's, as a table cell."""
    origins, directions = box_rays(vertices, 10_000, seed=seed)
    t_ref = embree_closest(vertices, faces, origins, directions)

    def run(config):
        bvh = trbvh.build(vertices, faces, **CONFIGS[config])
        n = differing(bvh.intersect(origins, directions).t, t_ref, float(np.abs(vertices).max()))
        return is_valid(bvh, vertices, faces, config) and n <= 1, \
            f"valid BVH; {n} of {len(origins):,} rays differ from Embree"

    return over_configs(run)


def case_far() -> list[list[str]]:
    vertices, faces = random_soup(3000, seed=14, offset=[1e6, -1e6, 1e6])
    return [["a scene 1e6 from the origin (float32 step 1/16)", agreement_with_embree(vertices, faces, seed=15)]]


def case_scales() -> list[list[str]]:
    """The power-of-two scales 2^k at which each configuration gives the unscaled tree exactly (bounds scaled), and
    the leaves at the ends of the range scanned."""
    vertices, faces = random_soup(5000, seed=28)
    exponents = list(range(-80, 81, 4))
    ranges, small, large, ok = [], set(), set(), True
    for config in CONFIGS:
        expected = trbvh.build(vertices, faces, **CONFIGS[config]).to_numpy()
        same = []
        for k in exponents:
            bvh = trbvh.build(vertices * np.float32(2.0**k), faces, **CONFIGS[config])
            got = bvh.to_numpy()
            if all(np.array_equal(got[x], expected[x]) for x in ("children", "prim_start", "prim_count", "prim_ids")):
                same.append(k)
            ok &= is_valid(bvh, vertices * np.float32(2.0**k), faces, config)
            if k == exponents[0]:
                small.add(bvh.stats["leaves"])
            if k == exponents[-1]:
                large.add(f"{bvh.stats['leaves']} leaves, depth {bvh.stats['depth']}")
        ok &= same == [k for k in exponents if min(same) <= k <= max(same)]
        ranges.append(f"{config} 2^{min(same)}..2^{max(same)}")
    text = (f"valid BVH at every scale; the unscaled tree exactly (bounds scaled) for {'; '.join(ranges)}. At 2^80 "
            f"the costs overflow float32 and saturate: {' / '.join(sorted(large))}. At 2^-80 the areas underflow to "
            f"0 and Eq. 2 collapses the tree to {', '.join(map(str, sorted(small)))} leaf (traced in O(N))")
    return [["the scene scaled by 2^k, k = -80 .. 80 step 4 (5,000 triangles of extent ~20)",
             text if ok else "**FAILED** " + text]]


def case_huge_traced() -> list[list[str]]:
    """Closest hits at tiny and huge scales against a float64 brute force (tests/rays.py)."""
    from rays import brute_force_closest

    base_v, faces = random_soup(1000, seed=31)
    exponents = (-60, -50, 40, 50, 70, 120)
    worst, hit_rates = {}, []
    for k in exponents:
        vertices = base_v * np.float32(2.0**k)
        origins, directions = box_rays(vertices, 1000, seed=32)
        t_ref, _ = brute_force_closest(vertices, faces, origins, directions)
        hit_rates.append(float(np.isfinite(t_ref).mean()))
        for config in CONFIGS:
            hits = trbvh.build(vertices, faces, **CONFIGS[config]).intersect(origins, directions)
            n = differing(hits.t, t_ref.astype(np.float32), 0.0)
            worst[k] = max(worst.get(k, 0), n)
    ok = max(worst.values()) <= 1 and min(hit_rates) > 0.3
    text = "; ".join(f"2^{k} (~{2.0**k:.0e}): {worst[k]} of 1,000 rays differ" for k in exponents)
    return [["closest hits at scales where n·p falls among float32's denormals (2^-43 and below) or past its range "
             "(2^43 on), and the edge functions too (2^64 on), against a float64 brute force", ("" if ok else "**FAILED** ") + f"worst configuration: {text}"]]


def case_layouts() -> list[list[str]]:
    vertices, faces = random_soup(1500, seed=17)
    wide = np.zeros((len(vertices), 7), np.float32)
    wide[:, 2:5] = vertices
    layouts = [np.asfortranarray(vertices), vertices.astype(np.float64), wide[:, 2:5],
               np.ascontiguousarray(vertices.T).T, vertices.tolist()]
    face_layouts = [np.asfortranarray(faces), faces.astype(np.int64), np.repeat(faces, 2, axis=0)[::2],
                    faces.astype(np.uint32), faces.tolist()]

    def run(config):
        expected = trbvh.build(vertices, faces, **CONFIGS[config]).to_numpy()
        same = 0
        for v, f in zip(layouts, face_layouts):
            got = trbvh.build(v, f, **CONFIGS[config]).to_numpy()
            same += all(np.array_equal(got[k], expected[k]) for k in expected)
        return same == len(layouts), f"{same} of {len(layouts)} layouts give identical arrays"

    return [["inputs: Fortran order, float64/int64, column views, strided rows, uint32, lists", over_configs(run)]]


def case_freed() -> list[list[str]]:
    vertices, faces = random_soup(2000, seed=20)
    origins, directions = box_rays(vertices, 5000, seed=21)

    def run(config):
        v, f = vertices.astype(np.float64), faces.astype(np.int64)
        bvh = trbvh.build(v, f, **CONFIGS[config])
        expected = bvh.intersect(origins, directions)
        v[:], f[:] = np.nan, -1
        del v, f
        gc.collect()
        got = bvh.intersect(origins, directions)
        ok = np.array_equal(got.t, expected.t) and np.array_equal(got.prim, expected.prim)
        return ok, "same hits after the arrays were overwritten, deleted and collected"

    return [["a Bvh after the caller's arrays are freed", over_configs(run)]]


def case_big() -> list[list[str]]:
    i, j = (a.ravel() for a in np.meshgrid(np.arange(BIG_GRID, dtype=np.float32),
                                           np.arange(BIG_GRID, dtype=np.float32), indexing="ij"))
    zero = np.zeros_like(i)
    c = {(dx, dy): np.stack([i + dx, j + dy, zero], axis=1) for dx in (0, 1) for dy in (0, 1)}
    vertices = np.stack([c[0, 0], c[1, 0], c[0, 1], c[1, 0], c[1, 1], c[0, 1]], axis=1).reshape(-1, 3)
    del i, j, zero, c
    faces = np.arange(len(vertices), dtype=np.int32).reshape(-1, 3)
    num = len(faces)
    t0 = time.perf_counter()
    bvh = trbvh.build(vertices, faces, builder="lbvh")
    seconds = time.perf_counter() - t0
    arrays = bvh.to_numpy()
    covered = np.array_equal(np.bincount(arrays["prim_ids"], minlength=num), np.ones(num))
    rng = np.random.default_rng(16)
    cell = rng.integers(0, BIG_GRID * BIG_GRID, size=20_000)
    frac = rng.uniform(0.05, 0.45, size=(len(cell), 2))
    x, y = cell // BIG_GRID + frac[:, 0], cell % BIG_GRID + frac[:, 1]
    hits = bvh.intersect(np.stack([x, y, np.full_like(x, 3.0)], axis=1).astype(np.float32),
                         np.tile(np.float32([0, 0, -1]), (len(cell), 1)))
    right = int((hits.prim == 2 * cell).sum())
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20
    ok = covered and right == len(cell)
    return [[f"{num:,} triangles, {len(vertices):,} vertices (both > 2^24), lbvh",
             f"{'' if ok else '**FAILED** '}every triangle in exactly one leaf; {right:,} of {len(cell):,} rays hit "
             f"the triangle below them; built in {seconds:.1f} s, peak memory {peak:.1f} GiB"]]


# --- cost of rays that must miss --------------------------------------------------------------------------------------

def bad_ray_costs(scene: str, num_rays: int, repeats: int) -> tuple[str, float]:
    mesh = load(scene)
    bvh = trbvh.build(mesh.vertices, mesh.faces)
    origins, directions = trbvh.rays.diffuse_rays(mesh, num_rays, seed=1)
    batches = {"normal": (origins, directions)}
    for name, column, value, which in (("NaN origin component", 0, np.nan, "o"),
                                       ("+Inf direction component", 1, np.inf, "d"),
                                       ("-Inf origin component", 2, -np.inf, "o")):
        o, d = origins.copy(), directions.copy()
        (o if which == "o" else d)[:, column] = value
        batches[name] = o, d
    batches["zero direction"] = origins, np.zeros_like(directions)
    d = directions.copy()
    d[np.random.default_rng(2).uniform(size=len(d)) < 0.5] = np.float32([np.nan, 0, 1])
    batches["half of them NaN direction, at random"] = origins, d
    rows, worst = [], 0.0
    for threads in (1, None):
        ms = {name: [] for name in batches}
        for name, (o, d) in batches.items():  # warm-up
            bvh.intersect(o, d, threads=threads)
        for _ in range(repeats):
            for name, (o, d) in batches.items():
                ms[name].append(median_time(lambda: bvh.intersect(o, d, threads=threads), repeats=1, warmup=0)[0])
        normal = statistics.median(ms["normal"])
        for name in batches:
            med = statistics.median(ms[name])
            ratio = med / normal
            if name != "normal":
                worst = max(worst, ratio)
            rows.append([name, "1" if threads == 1 else "all", f"{med * 1e6 / num_rays:.1f}", f"{ratio:.3f}×",
                         f"{bvh.intersect(*batches[name]).hit.mean():.1%}"])
    text = table(["rays", "threads", "ns per ray", "ratio to normal rays", "rays hit"], rows)
    text += (f"\n\n{scene} ({mesh.num_triangles:,} triangles, builder trbvh), {num_rays:,} diffuse rays (seed 1), "
             f"closest hit; median of {repeats} runs after a warm-up, batches taking turns. Worst ratio "
             f"{worst:.3f}× (the issue asks for < 2.5×): a ray with a NaN or infinite component or a zero direction "
             f"is turned away before traversal.")
    return text, worst


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--rays", type=int, default=300_000)
    parser.add_argument("--scene", default="sponza")
    parser.add_argument("--no-big", action="store_true", help="leave out the 16.8M-triangle case")
    args = parser.parse_args()
    scene = args.scene if args.scene in available_scenes() or args.scene == "demo" else "demo"

    cost_text, worst = bad_ray_costs(scene, args.rays, args.repeats)
    print(cost_text, flush=True)
    rows = []
    for case in (case_garbage_raise, case_garbage_skip, case_bad_rays, case_copies, case_equal_centroids, case_far,
                 case_scales, case_huge_traced, case_layouts, case_freed):
        rows += case()
        print(" | ".join(rows[-1]), flush=True)
    if args.no_big:
        rows.append(["more than 2^24 triangles", "left out (--no-big)"])
    else:
        rows += case_big()
    print(" | ".join(rows[-1]), flush=True)
    body = ("### Cases\n\n" + table(["case", "result (this run)"], rows) +
            f"\n\nConfigurations: {', '.join(CONFIGS)}. 'Differ from Embree': one side hits and the other misses, or "
            "the distances differ by more than 1e-4 relative plus 1e-6 of the largest coordinate (float32 rounding "
            "of the scene). Garbage of all magnitudes (finite corners up to ±3e38) is only built and traced, not "
            "compared: Embree's float32 test overflows on such triangles (tests/test_robustness.py). A hypothesis "
            "fuzz of build + intersect on small degenerate meshes against Embree, exact integer arithmetic deciding "
            "where they differ, runs in tests/test_fuzz.py.\n\n"
            "### Rays that must miss: cost per ray\n\n" + cost_text)
    write_report("robustness", "Robustness: hostile inputs, after Embree's verify suite", body)
    if worst >= 2.5:
        sys.exit(f"rays that must miss cost {worst:.2f}× normal rays (limit 2.5×)")


if __name__ == "__main__":
    main()
