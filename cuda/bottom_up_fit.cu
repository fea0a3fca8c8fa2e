#include "bottom_up_fit.cuh"
#include "bottom_up_walk.cuh"
#include "cuda_check.hpp"
#include "launch.cuh"
#include "stream.hpp"

namespace trbvh::cuda {

namespace {

/// Thread k walks up from leaf k carrying the box, N, C (and with `kPlan` the final size and height) of the
/// node it comes from, so that at a parent it reads only the sibling's, once the counter lets it in; the
/// parent's children and parent, which the fit never changes, are read before the counter. A counter is
/// spent once its second walk has passed: with `kPlan` it keeps its node's height in the final tree for
/// the walk that visits the parent.
template <bool kPlan>
__global__ void fit_kernel(TreeView t, SahParams sah, std::uint32_t* arrivals, CollapsePlan plan) {
    const std::int32_t k = blockIdx.x * blockDim.x + threadIdx.x;
    if (k >= t.m) return;
    std::int32_t node = t.m - 1 + k;
    Aabb box = t.box[node];
    std::int32_t count = 1, final_size = 1, height = 0;
    float cost = collapsed_cost(sah, box.half_area(), 1);
    t.count[node] = count;
    t.cost[node] = cost;
    for (std::int32_t p = t.parent[node]; p >= 0;) {
        const std::int32_t l = t.left[p], r = t.right[p], up = t.parent[p];
        if (!second_arrival(arrivals, p)) return;
        const bool from_left = l == node;
        const std::int32_t sibling = from_left ? r : l;
        const Aabb sibling_box = t.box[sibling];
        const std::int32_t sibling_count = t.count[sibling];
        const float sibling_cost = t.cost[sibling];
        // Children in their own order (l, r), as the CPU's refit takes them.
        box = from_left ? merge(box, sibling_box) : merge(sibling_box, box);
        const float area = box.half_area();
        count += sibling_count;
        const SubtreeCost choice = from_left ? subtree_choice(sah, area, count, cost, sibling_cost)
                                             : subtree_choice(sah, area, count, sibling_cost, cost);
        cost = choice.cost;
        t.box[p] = box;
        t.count[p] = count;
        t.cost[p] = cost;
        if (kPlan) {  // the collapse decision (collapse_plan.cuh), in the area's place
            final_size = choice.as_leaf ? 1 : 1 + final_size + final_size_of(t, plan.final_size, sibling);
            plan.final_size[p] = final_size;
            if (choice.as_leaf && count > kThreadSortMax) atomicAdd(plan.large_bound, 1);
            const auto sibling_height = t.is_leaf(sibling) ? 0 : static_cast<std::int32_t>(arrivals[sibling]);
            height = choice.as_leaf ? 0 : 1 + max(height, sibling_height);
            arrivals[p] = static_cast<std::uint32_t>(height);
            if (up < 0) *plan.depth = height;
        } else {
            t.area[p] = area;
        }
        node = p;
        p = up;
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
