"""Where a CUDA build's GPU time goes, kernel by kernel: builds one configuration of bench_cuda.py (after warm-ups)
between profiler start and stop; bench/profile_cuda.sh runs it under Nsight Compute and writes each kernel's duration.
Usage: python bench/profile_cuda.py {lbvh,trbvh,trbvh-split} [--tiles 12] [--repeats 5]
"""

from __future__ import annotations

import argparse

import trbvh
from bench_cuda import CONFIGS, tiled
from common import load


def main() -> None:
    configs = {"lbvh": CONFIGS[0][1], "trbvh": CONFIGS[1][1], "trbvh-split": CONFIGS[2][1]}
    parser = argparse.ArgumentParser()
    parser.add_argument("config", choices=sorted(configs))
    parser.add_argument("--tiles", type=int, default=12, help="copies of dragon (1: dragon alone)")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    import cupy

    mesh = load("dragon")
    if args.tiles > 1:
        mesh = tiled(mesh, args.tiles)
    vertices, faces = cupy.asarray(mesh.vertices), cupy.asarray(mesh.faces)
    for _ in range(3):
        trbvh.build(vertices, faces, device="cuda", **configs[args.config])
    cupy.cuda.runtime.deviceSynchronize()
    cupy.cuda.runtime.profilerStart()
    for _ in range(args.repeats):
        trbvh.build(vertices, faces, device="cuda", **configs[args.config])
    cupy.cuda.runtime.deviceSynchronize()
    cupy.cuda.runtime.profilerStop()


if __name__ == "__main__":
    main()
