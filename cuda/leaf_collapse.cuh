// Stage 5 on the GPU, post-processing (§3.1): collapse every subtree where Eq. 2 picks the leaf case
// (and no ancestor does) into one leaf, gather its references into a contiguous range, and emit the
// final BVH in depth-first pre-order: exactly the arrays of the CPU's cpu::leaf_collapse.
//
// No atomic counter decides a position: a final node's pre-order index and its reference offset follow
// from the sizes of the final subtrees left of its path to the root, which each node sums on its own
// walk up. A leaf's triangle ids are sorted and repeats of one triangle merged (§3.1, pre-splitting
// makes them), then the ranges are compacted by a scan of the freed slots.
#pragma once

#include "device_bvh.hpp"
#include "device_tree.cuh"

namespace trbvh::cuda {

/// Frees the tree's areas and costs once the collapse has read them, before the output is allocated.
void leaf_collapse(DeviceTree& tree, const SahParams& sah, DeviceBvh& out);

}  // namespace trbvh::cuda
