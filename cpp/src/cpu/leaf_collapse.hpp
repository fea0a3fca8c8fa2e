// Stage 5, post-processing (§3.1): collapse every subtree where Eq. 2 picks the leaf case (and no
// ancestor does) into one leaf, gather its references into a contiguous range, and emit the final BVH
// in depth-first pre-order. References of one triangle that fall into one leaf are merged (§3.1).
#pragma once

#include "cpu/binary_tree.hpp"
#include "trbvh/bvh.hpp"

namespace trbvh::cpu {

void leaf_collapse(const BinaryTree& tree, const References& refs, Bvh& out, int threads);

}  // namespace trbvh::cpu
