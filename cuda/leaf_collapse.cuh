// Stage 5 on the GPU, post-processing (§3.1): collapse every subtree where Eq. 2 picks the leaf case
// (and no ancestor does) into one leaf, gather its references into a contiguous range, and emit the
// final BVH in depth-first pre-order: exactly the arrays of the CPU's cpu::leaf_collapse.
//
// No atomic counter decides a position. A bottom-up pass finds each node's final subtree size (for the LBVH
// the fit does, with the final tree's depth). The LBVH's tree, numbered by leaf ranges, then gives every
// final node its index from two scans over the leaf positions (see emit_chains). In any other tree each
// internal node sums the edges of its path to the root into its index, reference offset and depth (see
// emit_by_paths), so that no node waits for its parent; the deepest node gives the tree's depth, which the
// trace copy's stack needs.
// A leaf's triangle ids are sorted and repeats of one triangle merged (§3.1; only pre-splitting makes
// them), and with repeats the ranges are compacted by a scan of the freed slots.
#pragma once

#include <functional>

#include "device_bvh.hpp"
#include "device_tree.cuh"

namespace trbvh::cuda {

/// `may_repeat`: whether a triangle can have several references (pre-splitting). `numbered_by_ranges`:
/// whether the tree is the LBVH's as built, numbered by leaf ranges (Karras 2012): its leaves under a node
/// are consecutive, so each final leaf's triangles are sorted where they lie and the tree's leaf_prim
/// becomes the output's prim_ids. `planned`: when the fit has already decided the collapse (collapse_plan.cuh),
/// its bound of large leaves and the final tree's depth, two ints in device memory; null to decide here.
/// `after_first_sync` runs right after the first host synchronization (the input check waits for it).
/// Reuses the tree's areas, and either its parents and costs (a planned tree numbered by ranges; the costs
/// are then freed) or its costs and its leaves' counts (the parents are then freed), once read, before the
/// output is allocated. Leaves the tree's depth in out.trace.depth.
void leaf_collapse(DeviceTree& tree, const SahParams& sah, bool may_repeat, bool numbered_by_ranges,
                   const std::int32_t* planned, DeviceBvh& out, const std::function<void()>& after_first_sync);

}  // namespace trbvh::cuda
