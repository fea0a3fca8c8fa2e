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

/// Puts a and b in order with selects instead of a branch.
inline void order(std::int32_t& a, std::int32_t& b) {
    const std::int32_t lo = a < b ? a : b, hi = a < b ? b : a;
    a = lo;
    b = hi;
}

/// Sorts the n triangle ids of one final leaf and merges repeats of one triangle; returns how many remain.
/// Leaves of 2 and 3 (most of them: 63% of dragon's LBVH leaves, against 33% of 1) are sorted and merged by
/// selects, so that no branch has to guess the order of their ids; up to 8 by insertion (core/leaf_ids.hpp, which
/// the GPU's collapse uses for leaves of up to 32), more by std::sort. Either way the ids come out sorted with
/// repeats merged, as on the GPU.
inline std::int32_t sort_and_merge(std::int32_t* ids, std::int32_t n) {
    if (n == 1) return 1;
    if (n == 2) {
        std::int32_t a = ids[0], b = ids[1];
        order(a, b);
        ids[0] = a;
        ids[1] = b;
        return a != b ? 2 : 1;
    }
    if (n == 3) {
        std::int32_t a = ids[0], b = ids[1], c = ids[2];
        order(a, b);
        order(b, c);
        order(a, b);
        // a <= b <= c: each id goes to the slot after the ones kept so far; a repeat is overwritten next.
        ids[0] = a;
        std::int32_t kept = a != b ? 2 : 1;
        ids[kept - 1] = b;
        ids[kept] = c;
        return kept + (c != b ? 1 : 0);
    }
    if (n <= 8)
        insertion_sort(ids, n);
    else
        std::sort(ids, ids + n);
    return copy_unique(ids, n, ids);
}

void leaf_collapse(const BinaryTree& tree, const References& refs, Bvh& out, int threads);

}  // namespace trbvh::cpu
