// Stage 4 on the GPU (§3.1): fit every node's box bottom-up and set C(n) of Eq. 2 on the way,
// by the atomic-counter walk of bottom_up_walk.cuh. The per-node formula is the CPU's refit_node
// (cpu/bottom_up_fit.hpp), children in the same order.
#pragma once

#include "collapse_plan.cuh"
#include "device_tree.cuh"
#include "trbvh/core/sah.hpp"

namespace trbvh::cuda {

/// Leaves (whose boxes are set) get N = 1 and C = Ct·A; internal nodes (whose N(n) the hierarchy set) the
/// union of their children, its area and C = min(Ci·A + C(l) + C(r), Ct·A·N).
/// With `plan` (the LBVH, whose tree the fit leaves final) each node's collapse is decided on the way too,
/// in place of its area.
void bottom_up_fit(const TreeView& tree, const SahParams& sah, const CollapsePlan* plan);

}  // namespace trbvh::cuda
