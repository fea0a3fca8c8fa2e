// Stage 4 on the GPU (§3.1): fit every node's box bottom-up and set N(n) and C(n) of Eq. 2 on the way,
// by the atomic-counter walk of bottom_up_walk.cuh. The per-node formula is the CPU's refit_node.
#pragma once

#include "collapse_plan.cuh"
#include "device_tree.cuh"
#include "trbvh/core/sah.hpp"

namespace trbvh::cuda {

/// Leaves (whose boxes are set) get N = 1 and C = Ct·A; internal nodes the union of their children, its
/// area, N = N(l) + N(r) and C = min(Ci·A + C(l) + C(r), Ct·A·N).
/// With `plan` (the LBVH, whose tree the fit leaves final) each node's collapse is decided on the way too,
/// in place of its area.
void bottom_up_fit(const TreeView& tree, const SahParams& sah, const CollapsePlan* plan);

/// Recomputes box, area, N and C of internal node `node` from its two children; returns the area.
__device__ __forceinline__ float refit_node(const TreeView& t, std::int32_t node, const SahParams& sah) {
    const std::int32_t l = t.left[node], r = t.right[node];
    const Aabb b = merge(t.box[l], t.box[r]);
    t.box[node] = b;
    const float a = b.half_area();
    t.area[node] = a;
    const std::int32_t n = t.count[l] + t.count[r];
    t.count[node] = n;
    t.cost[node] = subtree_cost(sah, a, n, t.cost[l], t.cost[r]);
    return a;
}

}  // namespace trbvh::cuda
