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
        },
        [&](std::int32_t node) { refit_node(tree, node, sah); });
}

}  // namespace trbvh::cpu
