#include "cpu/bottom_up_fit.hpp"

#include "cpu/bottom_up_traversal.hpp"

namespace trbvh::cpu {

void bottom_up_fit(BinaryTree& tree, const References& refs, const SahParams& sah, int threads) {
    bottom_up_traversal(
        tree, threads,
        [&](std::int32_t k, std::int32_t node) {
            const Aabb& b = refs.box[tree.leaf_ref[k]];
            tree.box[node] = b;
            const float a = b.half_area();
            tree.area[node] = a;
            tree.count[node] = 1;
            tree.cost[node] = collapsed_cost(sah, a, 1);
            tree.final_size[node] = 1;
        },
        [&](std::int32_t node) { refit_node(tree, node, sah); });
}

void refit_final_sizes(BinaryTree& tree, const SahParams& sah, int threads) {
    bottom_up_traversal(
        tree, threads, [&](std::int32_t, std::int32_t node) { tree.final_size[node] = 1; },
        [&](std::int32_t node) {
            const std::int32_t l = tree.left[node], r = tree.right[node];
            const bool as_leaf = prefers_leaf(sah, tree.area[node], tree.count[node], tree.cost[l], tree.cost[r]);
            tree.final_size[node] = as_leaf ? 1 : 1 + tree.final_size[l] + tree.final_size[r];
        });
}

}  // namespace trbvh::cpu
