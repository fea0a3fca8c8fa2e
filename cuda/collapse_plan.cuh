// The decision of the leaf collapse (§3.1) at one node: whether Eq. 2 picks the leaf case there, and the
// size of the node's subtree in the final BVH. Taken bottom-up, by the collapse's own walk or, for the
// LBVH, whose C(n) are final once fitted, by the fit on its way up.
#pragma once

#include <cstdint>

#include "device_tree.cuh"
#include "trbvh/core/sah.hpp"

namespace trbvh::cuda {

/// Leaves of up to this many references are gathered, sorted and merged by one thread in registers;
/// larger ones go through CUB's segmented sort.
constexpr std::int32_t kThreadSortMax = 32;

struct CollapsePlan {
    /// Final subtree size per internal node: 1 where Eq. 2 picks the leaf case, else at least 3. It lives
    /// in the tree's area array: a node's area is read once, by the decision that overwrites it.
    std::int32_t* final_size;
    /// Collapsed nodes too large for a thread's sort: an upper bound of the large final leaves.
    std::int32_t* large_bound;
    /// The final tree's depth, for a plan the fit takes (it follows the heights up to the root); else null.
    std::int32_t* depth;
};

/// The final subtree size of node v: 1 for a leaf of the intermediate tree, else its entry.
__device__ __forceinline__ std::int32_t final_size_of(const TreeView& t, const std::int32_t* final_size,
                                                       std::int32_t v) {
    return t.is_leaf(v) ? 1 : final_size[v];
}

}  // namespace trbvh::cuda
