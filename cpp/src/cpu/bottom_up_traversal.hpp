// Parallel bottom-up traversal (Karras 2012 §4, used by the paper in §3.1 and §4.6): one walk per
// leaf towards the root; an atomic counter per internal node stops the first walk to arrive and lets the
// second continue, so a node is visited only after its whole subtree, and each node exactly once.
#pragma once

#include <atomic>
#include <cstdint>
#include <memory>

#include "cpu/binary_tree.hpp"

namespace trbvh::cpu {

/// Calls visit_leaf(k, node) for every leaf and then visit_internal(node) for every internal node once
/// both of its children are done. visit_internal may restructure the node's subtree (§4.6), but not the
/// node's own parent link. Acquire/release ordering on the counters makes a child's writes visible to
/// the walk that visits its parent.
template <class LeafFn, class InternalFn>
void bottom_up_traversal(const BinaryTree& tree, int threads, LeafFn visit_leaf, InternalFn visit_internal) {
    const std::int32_t m = tree.num_leaves;
    if (m == 0) return;
    std::unique_ptr<std::atomic<std::uint32_t>[]> arrivals(new std::atomic<std::uint32_t>[m > 1 ? m - 1 : 1]);
    for (std::int32_t i = 0; i < m - 1; ++i) arrivals[i].store(0, std::memory_order_relaxed);
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::int32_t k = 0; k < m; ++k) {
        std::int32_t node = tree.leaf_node(k);
        visit_leaf(k, node);
        std::int32_t p = tree.parent[node];
        while (p >= 0) {
            if (arrivals[p].fetch_add(1, std::memory_order_acq_rel) == 0) break;
            visit_internal(p);
            p = tree.parent[p];
        }
    }
}

}  // namespace trbvh::cpu
