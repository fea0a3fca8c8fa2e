"""The `trbvh` command: `trbvh demo`, `trbvh info FILE`, `trbvh bench [SCENES...]`, `trbvh calibrate` and
`trbvh render FILE -o out.png`."""

from __future__ import annotations

import argparse
import sys

from rich.console import Console
from rich.progress import BarColumn, Progress, SpinnerColumn, TextColumn, TimeElapsedColumn
from rich.table import Table

from . import BUILDERS, build, demo_scene, load_mesh
from .benchmark import CONFIGS, Settings, check_settings, scene_rays
from .crossover import Candidate, Range, best_ranges, describe_ranges

DEMO_CONFIGS = ("lbvh", "trbvh", "trbvh_split", "sweep_sah", "sbvh")


def _progress(console: Console) -> Progress:
    return Progress(SpinnerColumn(), TextColumn("{task.description}"), BarColumn(),
                    TextColumn("{task.completed}/{task.total}"), TimeElapsedColumn(), console=console)


def cmd_demo(args) -> int:
    """Builds the demo scene with every builder (and TRBVH with 30% splits), then traces diffuse rays in each BVH
    and ends with the crossover summary: the ranges of rays per frame where each builder gives the shortest frame."""
    from .benchmark import measure_config, scene_crossover

    console = Console()
    with console.status(f"generating the demo scene ({args.triangles:,} triangles)"):
        mesh = demo_scene(args.triangles)
    settings = Settings(rays=args.rays, repeats=3, build_budget_s=4.0, views=2, threads=args.threads)
    check_settings(settings)
    with console.status("diffuse rays from 2 viewpoints"):
        _, _, rays = scene_rays(mesh, None, settings)
    table = Table(title=f"trbvh demo: procedural town, {mesh.num_triangles:,} triangles")
    for col in ("builder", "split budget", "build ms", "Mtris/s", "SAH", "Mrays/s"):
        table.add_column(col, justify="right" if col != "builder" else "left")
    rows = []
    for key in DEMO_CONFIGS:
        config = CONFIGS[key]
        with console.status(f"{config.label}: building, then tracing {sum(len(o) for o, _ in rays):,} diffuse rays"):
            row = measure_config(mesh, config, rays, settings, single_thread=False)
        rows.append(row)
        table.add_row(config.builder, f"{config.split_budget:.1f}", f"{row['build_ms']:.1f}",
                      f"{mesh.num_triangles / row['build_ms'] / 1e3:.1f}", f"{row['sah']:.2f}", f"{row['mrays']:.2f}")
    console.print(table)
    ranges = [Range(r["config"], r["k_from"], r["k_to"]) for r in scene_crossover(rows)["ranges"]]
    console.print("Crossover (paper Fig. 4), the shortest frame (build + K rays) for K rays per frame in [1e4, 1e12]"
                  f" on this machine's CPU: {describe_ranges(ranges, lambda key: CONFIGS[key].label)}.")
    console.print("The paper, on a GPU (GTX Titan, average of 20 scenes): LBVH below 7M rays per frame, TRBVH "
                  "7M–25G, SweepSAH beyond. `trbvh bench` measures this on your scenes.")
    return 0


def cmd_info(args) -> int:
    console = Console()
    mesh = load_mesh(args.file)
    bvh = build(mesh.vertices, mesh.faces, builder=args.builder, threads=args.threads)
    s = bvh.stats
    table = Table(title=f"{args.file}: {mesh.num_triangles:,} triangles, {mesh.vertices.shape[0]:,} vertices")
    table.add_column("stat")
    table.add_column("value", justify="right")
    table.add_row("builder", s["builder"])
    table.add_row("SAH cost (Eq. 1)", f"{bvh.sah_cost():.3f}")
    for key in ("nodes", "leaves", "references", "depth"):
        table.add_row(key, f"{s[key]:,}")
    for stage, ms in s["times_ms"].items():
        table.add_row(f"{stage} ms", f"{ms:.2f}")
    table.add_row("total ms", f"{s['total_ms']:.2f}")
    console.print(table)
    return 0


def _configs(values: list[str] | None) -> tuple[str, ...]:
    if not values:
        return tuple(CONFIGS)
    return tuple(k for v in values for k in v.split(",") if k)


def cmd_bench(args) -> int:
    from .benchmark import run, write_outputs
    from .benchmark_report import summary_lines

    console = Console()
    base = dict(device=args.device, configs=_configs(args.builders), threads=args.threads, embree=not args.no_embree)
    for name in ("rays", "repeats", "views", "demo_triangles"):
        if getattr(args, name) is not None:
            base[name] = getattr(args, name)
    settings = Settings.quick(**base) if args.quick else Settings(**base)
    try:
        import matplotlib  # noqa: F401  (checked before the run, not after it)
    except ImportError:
        raise RuntimeError("bench: the Fig. 4 PNG needs matplotlib (pip install 'trbvh[bench]')") from None
    with _progress(console) as progress:
        results = run(args.scenes or ["demo"], settings, progress)
    paths = write_outputs(results, args.out, args.name)
    for line in summary_lines(results):
        console.print(f"best builder by rays per frame, {line}")
    for kind, path in paths.items():
        console.print(f"{kind}: {path}")
    return 0


def cmd_calibrate(args) -> int:
    from .calibration import calibrate, calibration_for

    console = Console()
    if args.show:
        data = calibration_for(args.device)
    else:
        with _progress(console) as progress:
            data = calibrate(args.device, triangles=args.triangles, rays=args.rays, threads=args.threads,
                             progress=progress)
        data["source"] = f"calibration just measured, cached in {data['path']}"
    console.print(f"builder='auto' on {args.device}: {data['source']}; scene of {data['triangles']:,} triangles")
    table = Table()
    for col in ("configuration", "build ms", "Mrays/s"):
        table.add_column(col, justify="right" if col != "configuration" else "left")
    for key, c in data["candidates"].items():
        table.add_row(CONFIGS[key].label, f"{c['build_s'] * 1e3:.1f}", f"{c['rays_per_s'] / 1e6:.2f}")
    console.print(table)
    cands = [Candidate(CONFIGS[k].label, c["build_s"], c["rays_per_s"]) for k, c in data["candidates"].items()]
    console.print(f"on this scene: {describe_ranges(best_ranges(cands))}")
    return 0


def _render_camera(args, mesh, bvh):
    """--viewpoint K: the benchmark's viewpoint K; else an interior is seen from its first viewpoint (from
    outside, a closed building shows only its walls) and an object framed from --azimuth/--elevation. The image's
    up is --up, else an interior's opening to the sky (camera.sky_up), else camera.guess_up."""
    from . import rays as rays_module
    from .camera import AXES, Camera, frame_camera, sky_up

    up = AXES[args.up] if args.up else None
    if args.viewpoint is not None or (args.azimuth is None and args.elevation is None
                                      and rays_module.scene_kind(mesh, bvh=bvh) == "interior"):
        index = args.viewpoint or 0
        camera = rays_module.viewpoints(mesh, max(index + 1, 3), bvh=bvh)[index]
        up = up or sky_up(bvh, mesh.vertices)
        return camera if up is None else Camera(camera.eye, camera.target, up, camera.fov)
    return frame_camera(mesh.vertices, azimuth=35.0 if args.azimuth is None else args.azimuth,
                        elevation=25.0 if args.elevation is None else args.elevation, up=up)


def cmd_render(args) -> int:
    import os

    from .render import ambient_occlusion, save_gray, save_heatmap, traversal_steps

    if not args.output.lower().endswith(".png"):
        raise ValueError(f"--output: expected a .png file name, got {args.output!r}")
    folder = os.path.dirname(os.path.abspath(args.output))
    if not os.path.isdir(folder):
        raise FileNotFoundError(f"--output: no such folder: {folder}")
    for name in ("width", "height", "samples"):
        if getattr(args, name) < 1:
            raise ValueError(f"--{name}: must be >= 1, got {getattr(args, name)}")
    if args.viewpoint is not None and args.viewpoint < 0:
        raise ValueError(f"--viewpoint: must be >= 0, got {args.viewpoint}")
    if args.max_steps is not None and not args.max_steps > 0:
        raise ValueError(f"--max-steps: must be > 0, got {args.max_steps}")
    console = Console()
    mesh = demo_scene(args.demo_triangles) if args.file == "demo" else load_mesh(args.file)
    if mesh.num_triangles == 0:
        raise ValueError(f"{args.file}: the mesh has no triangles")
    options = {}
    if args.builder == "auto":
        options["rays_per_frame"] = args.width * args.height * (1 if args.heatmap else 1 + args.samples)
    bvh = build(mesh.vertices, mesh.faces, builder=args.builder, threads=args.threads, **options)
    if "auto" in bvh.stats:
        console.print(f"builder='auto' for {options['rays_per_frame']:,} rays: {bvh.stats['auto']['reason']}")
    camera = _render_camera(args, mesh, bvh)
    if args.heatmap:
        steps = traversal_steps(bvh, camera, args.width, args.height, threads=args.threads)
        vmax = save_heatmap(args.output, steps, args.max_steps)
        console.print(f"{args.output}: traversal steps per pixel ({bvh.stats['builder']}, SAH {bvh.sah_cost():.2f}): "
                      f"mean {steps.mean():.1f}, max {steps.max()}, colour scale 0–{vmax:.0f}")
    else:
        image = ambient_occlusion(bvh, mesh, camera, args.width, args.height, samples=args.samples,
                                  radius=args.radius, threads=args.threads)
        save_gray(args.output, image)
        console.print(f"{args.output}: ambient occlusion, {args.width}×{args.height}, {args.samples} rays per pixel "
                      f"({bvh.stats['builder']})")
    return 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="trbvh", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser("demo", help="build the built-in demo scene with every builder")
    demo.add_argument("--triangles", type=int, default=1_000_000)
    demo.add_argument("--threads", type=int, default=None)
    demo.add_argument("--rays", type=int, default=100_000, help="diffuse rays for the crossover summary")
    demo.set_defaults(func=cmd_demo)
    info = sub.add_parser("info", help="load a mesh, build its BVH, print the stats")
    info.add_argument("file")
    info.add_argument("--builder", default=BUILDERS[0], choices=BUILDERS)
    info.add_argument("--threads", type=int, default=None)
    info.set_defaults(func=cmd_info)

    bench = sub.add_parser("bench", help="build time, SAH and diffuse-ray throughput of every builder; Tables 3/4 "
                                         "and Fig. 4 (JSON, Markdown, PNG)")
    bench.add_argument("scenes", nargs="*", help="mesh files, or 'demo' (default); append ':interior' or ':object' "
                                                 "to choose the kind of viewpoints (detected otherwise)")
    bench.add_argument("--device", default="cpu", choices=("cpu", "cuda"))
    bench.add_argument("--builders", nargs="+", metavar="CONFIG",
                       help=f"configurations to measure, of {', '.join(CONFIGS)} (default: all)")
    bench.add_argument("--rays", type=int, help="diffuse rays per scene (default 500,000; --quick 20,000)")
    bench.add_argument("--repeats", type=int, help="timed runs per measurement (default 3; --quick 1)")
    bench.add_argument("--views", type=int, help="viewpoints per scene (default: 3 for objects, 5 for interiors)")
    bench.add_argument("--demo-triangles", type=int, help="size of the demo scene (default 1,000,000; --quick 50,000)")
    bench.add_argument("--quick", action="store_true", help="few rays and runs, a small demo scene")
    bench.add_argument("--threads", type=int, default=None)
    bench.add_argument("--no-embree", action="store_true", help="leave out the Embree reference row")
    bench.add_argument("--out", default="trbvh-bench", help="folder for the JSON, Markdown and PNG")
    bench.add_argument("--name", default=None, help="file name stem (default crossover, crossover_cuda)")
    bench.set_defaults(func=cmd_bench)

    calib = sub.add_parser("calibrate", help="measure the builders for builder='auto' and cache the numbers")
    calib.add_argument("--device", default="cpu", choices=("cpu", "cuda"))
    calib.add_argument("--triangles", type=int, default=100_000)
    calib.add_argument("--rays", type=int, default=100_000)
    calib.add_argument("--threads", type=int, default=None)
    calib.add_argument("--show", action="store_true", help="print the numbers auto uses now, measure nothing")
    calib.set_defaults(func=cmd_calibrate)

    render = sub.add_parser("render", help="ambient occlusion, or traversal steps per pixel, through trbvh's rays")
    render.add_argument("file", help="a mesh file, or 'demo'")
    render.add_argument("-o", "--output", required=True, help="the PNG to write")
    render.add_argument("--width", type=int, default=640)
    render.add_argument("--height", type=int, default=480)
    render.add_argument("--samples", type=int, default=8, help="ambient occlusion rays per pixel")
    render.add_argument("--radius", type=float, default=None, help="occlusion ray length (default: 10%% of the "
                                                                   "scene's diagonal)")
    render.add_argument("--heatmap", action="store_true", help="traversal steps of each pixel's primary ray")
    render.add_argument("--max-steps", type=float, default=None, help="top of the heat map's colour scale "
                                                                      "(default: 99th percentile)")
    render.add_argument("--builder", default="trbvh", choices=BUILDERS + ("auto",))
    render.add_argument("--viewpoint", type=int, default=None, help="look from the benchmark's viewpoint K instead")
    render.add_argument("--azimuth", type=float, default=None, help="degrees around the up axis (default 35)")
    render.add_argument("--elevation", type=float, default=None, help="degrees above the horizon (default 25); "
                                                                      "without either, interiors are seen from "
                                                                      "within")
    render.add_argument("--up", choices=("x", "y", "z"), default=None, help="the world's up axis (default: z for "
                                                                           "flat scenes, else y)")
    render.add_argument("--demo-triangles", type=int, default=200_000)
    render.add_argument("--threads", type=int, default=None)
    render.set_defaults(func=cmd_render)
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, TypeError, FileNotFoundError, RuntimeError) as exc:
        print(f"trbvh: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
