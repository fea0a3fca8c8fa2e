"""The `trbvh` command: `trbvh demo` and `trbvh info FILE`."""

from __future__ import annotations

import argparse
import sys
import time

from rich.console import Console
from rich.table import Table

from . import BUILDERS, build, demo_scene, load_mesh


def _timed_build(mesh, builder: str, threads, repeats: int = 3):
    """Median wall time of `repeats` builds after one warm-up, and the last BVH."""
    bvh = build(mesh.vertices, mesh.faces, builder=builder, threads=threads)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        bvh = build(mesh.vertices, mesh.faces, builder=builder, threads=threads)
        times.append((time.perf_counter() - t0) * 1e3)
    times.sort()
    return times[len(times) // 2], bvh


def cmd_demo(args) -> int:
    console = Console()
    with console.status(f"generating the demo scene ({args.triangles:,} triangles)"):
        mesh = demo_scene(args.triangles)
    table = Table(title=f"trbvh demo: procedural town, {mesh.num_triangles:,} triangles")
    for col in ("builder", "triangles", "build ms", "Mtris/s", "SAH"):
        table.add_column(col, justify="right" if col != "builder" else "left")
    for builder in BUILDERS:
        with console.status(f"building with {builder}"):
            ms, bvh = _timed_build(mesh, builder, args.threads)
        table.add_row(builder, f"{mesh.num_triangles:,}", f"{ms:.1f}", f"{mesh.num_triangles / ms / 1e3:.1f}",
                      f"{bvh.sah_cost():.2f}")
    console.print(table)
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


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="trbvh", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    demo = sub.add_parser("demo", help="build the built-in demo scene with every builder")
    demo.add_argument("--triangles", type=int, default=1_000_000)
    demo.add_argument("--threads", type=int, default=None)
    demo.set_defaults(func=cmd_demo)
    info = sub.add_parser("info", help="load a mesh, build its BVH, print the stats")
    info.add_argument("file")
    info.add_argument("--builder", default=BUILDERS[0], choices=BUILDERS)
    info.add_argument("--threads", type=int, default=None)
    info.set_defaults(func=cmd_info)
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, TypeError, FileNotFoundError) as exc:
        print(f"trbvh: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
