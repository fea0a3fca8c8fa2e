#!/usr/bin/env bash
# One run on a machine with an NVIDIA GPU (an H100), from the repository root: build with CUDA, then the GPU
# benchmarks (bench_gpu_trace, bench_cuda) and the GPU tests while the rest of the test suite runs on the CPU
# beside them, each step under its own time limit inside an overall budget, so that a hang cannot eat the run; last,
# if time is left, `trbvh bench --device cuda` on two scenes. Expects the scenes in .scenes and, for test packages
# the machine lacks, wheels in .whl/test (installed into /tmp/site, which PYTHONPATH must name). Logs and reports
# go to $OUT (default bench/out/device).
# With TRBVH_PREBUILT naming a folder that holds trbvh already installed for this machine's Python and card (built
# on any machine with nvcc, e.g. `python3.12 -m pip install --no-build-isolation --no-deps --target DIR
# -C cmake.define.TRBVH_CUDA=ON -C cmake.define.CMAKE_CUDA_ARCHITECTURES=90 .`), the run uses it instead of
# building here, which saves the few minutes the CUDA build takes on the GPU machine.
#   bash bench/device_run.sh [seconds]   (the budget, default 560; under 450 a shorter run: the GPU tests first,
#                                          bench_cuda without experiments, fewer rays, no CLI run)
set -u
OUT=${OUT:-bench/out/device}
BUDGET=${1:-560}
mkdir -p "$OUT" bench/out
LOG="$OUT/run.log"
export PYTHONUNBUFFERED=1 TRBVH_SCENES=.scenes CMAKE_BUILD_PARALLEL_LEVEL=16

# Runs "$@" under min(cap, what is left of the budget) seconds, logging to $LOG.
step() {
    local cap=$1 name=$2
    shift 2
    local left=$((BUDGET - SECONDS))
    local limit=$((cap < left ? cap : left))
    if ((limit < 10)); then
        echo "=== $name: skipped, budget spent" | tee -a "$LOG"
        return 1
    fi
    echo "=== $name (limit ${limit}s, at ${SECONDS}s)" | tee -a "$LOG"
    timeout -k 5 "$limit" "$@" 2>&1 | tee -a "$LOG"
    local rc=${PIPESTATUS[0]}
    echo "=== $name: rc=$rc after ${SECONDS}s" | tee -a "$LOG"
    return "$rc"
}

nvidia-smi -L 2>&1 | tee -a "$LOG"
nvcc --version 2>&1 | tail -1 | tee -a "$LOG"

# Test-only wheels (.whl/test) for what the image lacks.
extra=()
for pair in pytest:pytest pluggy:pluggy iniconfig:iniconfig hypothesis:hypothesis sortedcontainers:sortedcontainers \
            matplotlib:matplotlib contourpy:contourpy cycler:cycler fontTools:fonttools kiwisolver:kiwisolver \
            pyparsing:pyparsing dateutil:python_dateutil; do
    python3 -c "import ${pair%%:*}" 2>/dev/null || extra+=(.whl/test/"${pair#*:}"-*.whl)
done
if ((${#extra[@]})); then
    echo "installing ${extra[*]}" | tee -a "$LOG"
    python3 -m pip install -q --no-index --no-deps --no-compile --no-cache-dir --upgrade --target /tmp/site \
        "${extra[@]}" 2>&1 | tee -a "$LOG"
fi

if [[ -n "${TRBVH_PREBUILT:-}" ]]; then
    export PYTHONPATH="$(cd "$TRBVH_PREBUILT" && pwd)${PYTHONPATH:+:$PYTHONPATH}"
    echo "using the trbvh installed in $TRBVH_PREBUILT" | tee -a "$LOG"
else
    step 150 build python3 -m pip install --no-build-isolation --no-deps -q -C cmake.define.TRBVH_CUDA=ON . || exit 1
fi
python3 -c "import trbvh; print(trbvh.build_info())" 2>&1 | tee -a "$LOG"
# The CPU tests in the background (6 threads) while the GPU benchmarks and tests run.
OMP_NUM_THREADS=6 timeout -k 5 $((BUDGET - SECONDS - 5)) python3 -m pytest -q -p no:cacheprovider -rfE tests \
    --ignore=tests/test_gpu_trace.py --ignore=tests/test_gpu_trace_api.py --ignore=tests/test_cuda_build.py \
    --ignore=tests/test_cuda_inputs.py --ignore=tests/test_cuda_availability.py >"$OUT/tests_rest.log" 2>&1 &
rest=$!
GPU_TESTS=(tests/test_gpu_trace.py tests/test_gpu_trace_api.py tests/test_cuda_build.py tests/test_cuda_inputs.py
           tests/test_cuda_availability.py)
if ((BUDGET >= 450)); then
    step $((BUDGET * 3 / 10)) bench_gpu_trace python3 bench/bench_gpu_trace.py --rays 4194304
    cp bench/out/gpu_trace.md "$OUT/" 2>/dev/null
    OMP_NUM_THREADS=8 step $((BUDGET - SECONDS - 120)) tests_gpu python3 -m pytest -q -p no:cacheprovider -rfEs \
        "${GPU_TESTS[@]}"
    step 150 bench_cuda python3 bench/bench_cuda.py
    cp bench/out/cuda.md "$OUT/" 2>/dev/null
else  # short: correctness first, then the build benchmark, then ray throughput with fewer rays
    OMP_NUM_THREADS=8 step 90 tests_gpu python3 -m pytest -q -p no:cacheprovider -rfEs "${GPU_TESTS[@]}"
    step 100 bench_cuda python3 bench/bench_cuda.py --skip-experiments --repeats 10
    cp bench/out/cuda.md "$OUT/" 2>/dev/null
    step $((BUDGET - SECONDS - 15)) bench_gpu_trace python3 bench/bench_gpu_trace.py --rays 1048576 --repeats 5 \
        --check 20000
    cp bench/out/gpu_trace.md "$OUT/" 2>/dev/null
fi
wait $rest
echo "=== tests_rest: rc=$? after ${SECONDS}s" | tee -a "$LOG"
tail -5 "$OUT/tests_rest.log" | tee -a "$LOG"
if ((BUDGET >= 450)); then
    step 120 bench_cli python3 -m trbvh.cli bench --device cuda --no-embree --rays 200000 --repeats 3 --out "$OUT" \
        .scenes/sibenik.obj .scenes/dragon.ply.gz
fi
echo "=== finished at ${SECONDS}s" | tee -a "$LOG"
