#!/usr/bin/env bash
# Kernel-by-kernel GPU time of the CUDA builds (bench/profile_cuda.py under Nsight Compute): for each configuration
# and scene, the duration of every kernel of one build after warm-ups, as CSV. Nsight Compute runs kernels one at a
# time with cold caches, so its durations are somewhat above those of a build's CUDA events.
# With KERNEL=<regex> set, also Nsight Compute's occupancy, warp-stall and memory sections for the first three
# launches of the kernels it matches in a TRBVH build of dragon (detail-<regex>.txt).
#   [KERNEL=treelet_round] bash bench/profile_cuda.sh [out dir]   (default bench/out/profile)
set -u
OUT=${1:-bench/out/profile}
mkdir -p "$OUT"
NCU=$(command -v ncu || ls /usr/local/cuda*/bin/ncu 2>/dev/null | head -1)
if [ -z "$NCU" ]; then
    echo "profile_cuda: no ncu (Nsight Compute) found" >&2
    exit 1
fi
for run in "lbvh 12" "trbvh 12" "trbvh 1" "trbvh-split 1"; do
    set -- $run
    "$NCU" --profile-from-start off --metrics gpu__time_duration.sum --csv \
        python3 bench/profile_cuda.py "$1" --tiles "$2" --repeats 1 >"$OUT/$1-x$2.csv" 2>"$OUT/$1-x$2.log"
done
if [ -n "${KERNEL:-}" ]; then
    "$NCU" --profile-from-start off -k "regex:$KERNEL" -c 3 --section SpeedOfLight --section Occupancy \
        --section LaunchStats --section WarpStateStats --section SchedulerStats --section MemoryWorkloadAnalysis \
        python3 bench/profile_cuda.py trbvh --tiles 1 --repeats 1 >"$OUT/detail-$KERNEL.txt" 2>&1
fi
ls "$OUT"
