#include "cpu/lbvh_hierarchy.hpp"

#include "trbvh/core/karras_hierarchy.hpp"

namespace trbvh::cpu {

void lbvh_hierarchy(const std::vector<std::uint64_t>& sorted_codes, const std::vector<std::int32_t>& sorted_refs,
                    BinaryTree& tree, int threads) {
    const std::int32_t m = static_cast<std::int32_t>(sorted_codes.size());
    tree.resize(m);
    for (std::int32_t k = 0; k < m; ++k) tree.leaf_ref[k] = sorted_refs[k];
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::int32_t i = 0; i < m - 1; ++i) {
        KarrasNode node = karras_internal_node(sorted_codes.data(), m, i);
        tree.left[i] = node.left;
        tree.right[i] = node.right;
        tree.parent[node.left] = i;
        tree.parent[node.right] = i;
    }
}

}  // namespace trbvh::cpu
