// Stage 4 (§3.1): fit every node's box bottom-up and set N(n) and C(n) of Eq. 2 on the way.
#pragma once

#include "cpu/binary_tree.hpp"
#include "trbvh/core/sah.hpp"

namespace trbvh::cpu {

/// Leaves take their reference's box, N = 1 and C = Ct·A; each internal node the union of its
/// children, N = N(l) + N(r) and C = min(Ci·A + C(l) + C(r), Ct·A·N).
void bottom_up_fit(BinaryTree& tree, const References& refs, const SahParams& sah, int threads);

/// Recomputes box, area, N and C of internal node `node` from its two children.
inline void refit_node(BinaryTree& tree, std::int32_t node, const SahParams& sah) {
    const std::int32_t l = tree.left[node], r = tree.right[node];
    tree.box[node] = merge(tree.box[l], tree.box[r]);
    const float a = tree.box[node].half_area();
    tree.area[node] = a;
    tree.count[node] = tree.count[l] + tree.count[r];
    tree.cost[node] = subtree_cost(sah, a, tree.count[node], tree.cost[l], tree.cost[r]);
}

}  // namespace trbvh::cpu
