// Device instantiation of the pre-split math of trbvh/core/split.hpp (paper §5): one thread per triangle
// computes its priority and split count and runs one split task, as a GPU's per-warp task pool would (without
// the clip when the task's box holds the whole triangle).
#include "trbvh/core/split.hpp"

__global__ void split_check(const trbvh::Vec3* corners, trbvh::MortonGrid grid, const trbvh::SplitTask* tasks,
                            trbvh::SplitTask* pieces, float* priority, long long* splits, int n, double d) {
    const int i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i >= n) return;
    const trbvh::Vec3 a = corners[3 * i], b = corners[3 * i + 1], c = corners[3 * i + 2];
    priority[i] = trbvh::split_priority(grid, a, b, c);
    splits[i] = trbvh::split_count(d, priority[i], 1 << 20) +
                static_cast<long long>(trbvh::priority_fixed_point(priority[i], 4));
    if (!trbvh::split_task_clipping_if_needed(grid, a, b, c, tasks[i], pieces[2 * i], pieces[2 * i + 1]))
        pieces[2 * i] = tasks[i];
}
