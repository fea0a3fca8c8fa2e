#include "cpu/lbvh_hierarchy.hpp"

#include "trbvh/core/karras_hierarchy.hpp"

namespace trbvh::cpu {

void lbvh_hierarchy(const NoInitVector<std::uint64_t>& sorted_codes, const NoInitVector<std::int32_t>& sorted_refs,
                    BinaryTree& tree, int threads) {
    const std::int32_t m = static_cast<std::int32_t>(sorted_codes.size());
    tree.resize(m);
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::int32_t i = 0; i < m; ++i) {
        tree.leaf_ref[i] = sorted_refs[i];
        if (i == m - 1) continue;
        KarrasNode node = karras_internal_node(sorted_codes.data(), m, i);
        tree.left[i] = node.left;
        tree.right[i] = node.right;
        tree.parent[node.left] = i;
        tree.parent[node.right] = i;
    }
    tree.range_numbered = true;
}

}  // namespace trbvh::cpu
