// Stage 5, post-processing (§3.1): collapse every subtree where Eq. 2 picks the leaf case (and no
// ancestor does) into one leaf, gather its references into a contiguous range, and emit the final BVH
// in depth-first pre-order. References of one triangle that fall into one leaf are merged (§3.1).
#pragma once

#include <algorithm>
#include <cstdint>

#include "cpu/binary_tree.hpp"
#include "trbvh/bvh.hpp"
#include "trbvh/core/leaf_ids.hpp"

namespace trbvh::cpu {

/// Sorts the n triangle ids of one final leaf and merges repeats of one triangle; returns how many remain.
/// Up to 8 are sorted by insertion (core/leaf_ids.hpp, which the GPU's collapse uses for leaves of up to 32),
/// more by std::sort; either way the ids come out sorted with repeats merged, as on the GPU.
inline std::int32_t sort_and_merge(std::int32_t* ids, std::int32_t n) {
    if (n <= 8)
        insertion_sort(ids, n);
    else
        std::sort(ids, ids + n);
    return copy_unique(ids, n, ids);
}

void leaf_collapse(const BinaryTree& tree, const References& refs, Bvh& out, int threads);

}  // namespace trbvh::cpu
