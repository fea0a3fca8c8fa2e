#!/usr/bin/env bash
# Kernel-by-kernel GPU time of the CUDA builds (bench/profile_cuda.py under Nsight Systems): for each configuration
# and scene, the kernel summary (total, instances, average) and the CUDA API summary of 5 builds, as CSV.
#   bash bench/profile_cuda.sh [out dir]   (default bench/out/profile)
set -u
OUT=${1:-bench/out/profile}
mkdir -p "$OUT"
NSYS=$(command -v nsys || ls /usr/local/cuda*/bin/nsys /opt/nvidia/nsight-systems/*/bin/nsys 2>/dev/null | head -1)
if [ -z "$NSYS" ]; then
    echo "profile_cuda: no nsys (Nsight Systems) found" >&2
    exit 1
fi
for run in "lbvh 12" "trbvh 12" "trbvh 1" "trbvh-split 1"; do
    set -- $run
    name="$1-x$2"
    "$NSYS" profile -t cuda --capture-range=cudaProfilerApi -o "$OUT/$name" --force-overwrite true \
        python3 bench/profile_cuda.py "$1" --tiles "$2" >"$OUT/$name.log" 2>&1
    "$NSYS" stats -q -r cuda_gpu_kern_sum,cuda_api_sum -f csv -o "$OUT/$name" "$OUT/$name.nsys-rep" >>"$OUT/$name.log" 2>&1
    rm -f "$OUT/$name.nsys-rep" "$OUT/$name.sqlite"
done
ls "$OUT"
