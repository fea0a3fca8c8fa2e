// Stage 4 (§3.1): fit every node's box bottom-up and set N(n) and C(n) of Eq. 2 on the way.
#pragma once

#include "cpu/binary_tree.hpp"
#include "trbvh/core/sah.hpp"

namespace trbvh::cpu {

/// Leaves take their reference's box, N = 1 and C = Ct·A; each internal node the union of its children,
/// N = N(l) + N(r) and C = min(Ci·A + C(l) + C(r), Ct·A·N). Final sizes: 1 for a leaf and where C takes
/// the leaf case, else 1 + the children's. The tree must be numbered by leaf ranges (binary_tree.hpp), as
/// every builder leaves it; the treelet rounds do not, and refit what they change themselves.
void bottom_up_fit(BinaryTree& tree, const References& refs, const SahParams& sah, int threads);

/// Recomputes the final size of every node from the tree's areas, N and C.
void refit_final_sizes(BinaryTree& tree, const SahParams& sah, int threads);

/// Sets C and the final size of internal node `node` from its area, N and its children (Eq. 2: ties go to
/// the leaf, as subtree_cost and prefers_leaf have it).
inline void refit_cost(BinaryTree& tree, std::int32_t node, const SahParams& sah) {
    const std::int32_t l = tree.left[node], r = tree.right[node];
    const SubtreeCost c = subtree_choice(sah, tree.area[node], tree.count[node], tree.cost[l], tree.cost[r]);
    tree.cost[node] = c.cost;
    tree.final_size[node] = c.as_leaf ? 1 : 1 + tree.final_size[l] + tree.final_size[r];
}

/// Recomputes box, area, N, C and the final size of internal node `node` from its two children.
inline void refit_node(BinaryTree& tree, std::int32_t node, const SahParams& sah) {
    const std::int32_t l = tree.left[node], r = tree.right[node];
    tree.box[node] = merge(tree.box[l], tree.box[r]);
    tree.area[node] = tree.box[node].half_area();
    tree.count[node] = tree.count[l] + tree.count[r];
    refit_cost(tree, node, sah);
}

}  // namespace trbvh::cpu
