#include "bottom_up_fit.cuh"
#include "bottom_up_walk.cuh"
#include "cuda_check.hpp"
#include "launch.cuh"
#include "stream.hpp"

namespace trbvh::cuda {

namespace {

template <bool kPlan>
__global__ void fit_kernel(TreeView t, SahParams sah, std::uint32_t* arrivals, CollapsePlan plan) {
    const std::int32_t k = blockIdx.x * blockDim.x + threadIdx.x;
    if (k >= t.m) return;
    const std::int32_t leaf = t.m - 1 + k;
    t.count[leaf] = 1;
    t.cost[leaf] = collapsed_cost(sah, t.box[leaf].half_area(), 1);
    for (std::int32_t p = t.parent[leaf]; p >= 0; p = t.parent[p]) {
        if (!second_arrival(arrivals, p)) return;
        const float area = refit_node(t, p, sah);
        if (kPlan) plan_collapse(t, p, area, sah, plan);
    }
}

}  // namespace

void bottom_up_fit(const TreeView& tree, const SahParams& sah, const CollapsePlan* plan) {
    DeviceBuffer<std::uint32_t> arrivals(tree.m > 1 ? tree.m - 1 : 1, "fit counters");
    check(cudaMemsetAsync(arrivals.data(), 0, arrivals.bytes(), backend_stream()), "fit counters");
    const unsigned blocks = blocks_for(static_cast<std::size_t>(tree.m));
    if (plan)
        fit_kernel<true><<<blocks, kBlockSize, 0, backend_stream()>>>(tree, sah, arrivals.data(), *plan);
    else
        fit_kernel<false><<<blocks, kBlockSize, 0, backend_stream()>>>(tree, sah, arrivals.data(), {});
    check_launch("bottom_up_fit");
}

}  // namespace trbvh::cuda
