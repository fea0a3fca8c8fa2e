#include "bottom_up_fit.cuh"
#include "bottom_up_walk.cuh"
#include "cuda_check.hpp"
#include "launch.cuh"
#include "stream.hpp"

namespace trbvh::cuda {

namespace {

/// Blocks per SM the fit is compiled for: all 2048 threads, so that as many walks wait on memory at once.
constexpr int kFitBlocksPerSm = 8;

/// Thread k walks up from leaf k carrying the box, C (and with `kPlan` the final size and height) of the
/// node it comes from, and the node's range of leaves, so that at a parent it reads only the sibling's, once
/// the parent's counter lets it in; the parent's children, parent and N(n) (which the hierarchy wrote), which
/// the fit never changes, are read before the counter. A parent whose leaves all lie within the block's
/// (nearly every node: those above a block boundary are few) has both walks in the block: its counter and the
/// child's values it needs are in shared memory, and the counter orders only within the block. Any other
/// parent's counter is in global memory and orders device-wide, and the sibling's values are read from the
/// tree's arrays, which every walk writes for each node it visits. A sibling that is a leaf is read from its
/// box (its C is computed again, as its own walk did). A global counter is spent once its second walk has
/// passed: with `kPlan` it keeps its node's height in the final tree (as does every node's entry) for the walk
/// that visits the parent.
template <bool kPlan>
__global__ void __launch_bounds__(kBlockSize, kFitBlocksPerSm)
    fit_kernel(TreeView t, SahParams sah, std::uint32_t* arrivals, CollapsePlan plan) {
    // Indexed by node id minus the block's first leaf: a node of the block's leaves is one end of its range.
    __shared__ Aabb shared_box[kBlockSize];
    __shared__ float shared_cost[kBlockSize];
    __shared__ std::int32_t shared_size[kPlan ? kBlockSize : 1], shared_height[kPlan ? kBlockSize : 1];
    __shared__ std::uint32_t shared_arrivals[kBlockSize];
    const std::int32_t first_leaf = static_cast<std::int32_t>(blockIdx.x) * kBlockSize;
    const std::int32_t end_leaf = min(first_leaf + kBlockSize, t.m);
    shared_arrivals[threadIdx.x] = 0;
    __syncthreads();
    const std::int32_t k = first_leaf + static_cast<std::int32_t>(threadIdx.x);
    if (k >= t.m) return;
    std::int32_t node = t.m - 1 + k, lo = k, hi = k;
    Aabb box = load_box(t.box + node);
    std::int32_t final_size = 1, height = 0;
    float cost = collapsed_cost(sah, box.half_area(), 1);
    t.count[node] = 1;
    t.cost[node] = cost;
    for (std::int32_t p = t.parent[node]; p >= 0;) {
        const std::int32_t l = t.left[p], r = t.right[p], up = t.parent[p], count = t.count[p];
        const bool from_left = l == node;
        const std::int32_t sibling = from_left ? r : l;
        if (from_left)
            hi = lo + count - 1;
        else
            lo = hi - count + 1;
        const bool in_block = lo >= first_leaf && hi < end_leaf;
        const bool node_in_shared = in_block && !t.is_leaf(node);
        if (node_in_shared) {
            shared_box[node - first_leaf] = box;
            shared_cost[node - first_leaf] = cost;
            if (kPlan) {
                shared_size[node - first_leaf] = final_size;
                shared_height[node - first_leaf] = height;
            }
        }
        if (in_block ? !second_arrival_in_block(shared_arrivals + (p - first_leaf)) : !second_arrival(arrivals, p))
            return;
        Aabb sibling_box;
        float sibling_cost;
        std::int32_t sibling_size = 1, sibling_height = 0;
        if (t.is_leaf(sibling)) {
            sibling_box = load_box(t.box + sibling);
            sibling_cost = collapsed_cost(sah, sibling_box.half_area(), 1);
        } else if (in_block) {
            sibling_box = shared_box[sibling - first_leaf];
            sibling_cost = shared_cost[sibling - first_leaf];
            if (kPlan) {
                sibling_size = shared_size[sibling - first_leaf];
                sibling_height = shared_height[sibling - first_leaf];
            }
        } else {
            sibling_box = load_box(t.box + sibling);
            sibling_cost = t.cost[sibling];
            if (kPlan) {
                sibling_size = plan.final_size[sibling];
                sibling_height = static_cast<std::int32_t>(arrivals[sibling]);
            }
        }
        // Children in their own order (l, r), as the CPU's refit takes them.
        box = from_left ? merge(box, sibling_box) : merge(sibling_box, box);
        const float area = box.half_area();
        const SubtreeCost choice = from_left ? subtree_choice(sah, area, count, cost, sibling_cost)
                                             : subtree_choice(sah, area, count, sibling_cost, cost);
        cost = choice.cost;
        store_box(t.box + p, box);
        t.cost[p] = cost;
        if (kPlan) {  // the collapse decision (collapse_plan.cuh), in the area's place
            final_size = choice.as_leaf ? 1 : 1 + final_size + sibling_size;
            plan.final_size[p] = final_size;
            if (choice.as_leaf && count > kThreadSortMax) atomicAdd(plan.large_bound, 1);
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
