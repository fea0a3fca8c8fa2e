#include "cpu/bottom_up_fit.hpp"

#include <atomic>
#include <memory>

#include "cpu/bottom_up_traversal.hpp"

namespace trbvh::cpu {

namespace {

/// Leaves ahead whose reference box is prefetched: the boxes are read in sorted order, scattered in memory.
constexpr std::int32_t kPrefetchLeaves = 16;

void fit_leaf(BinaryTree& tree, const References& refs, const SahParams& sah, std::int32_t k) {
    const std::int32_t node = tree.leaf_node(k);
    const Aabb& b = refs.box[tree.leaf_ref[k]];
    tree.box[node] = b;
    const float a = b.half_area();
    tree.area[node] = a;
    tree.count[node] = 1;
    tree.cost[node] = collapsed_cost(sah, a, 1);
    tree.final_size[node] = 1;
}

}  // namespace

void bottom_up_fit(BinaryTree& tree, const References& refs, const SahParams& sah, int threads) {
    // bottom_up_traversal's walks (Karras 2012 §4), arranged so that fewer nodes need their counter: every
    // leaf is fitted first, in one parallel pass; then a walk starts at each node whose children are both
    // leaves, and a node with one leaf child is visited by the walk that arrives from its other child right
    // away. Only a node with two internal children stops the first walk to arrive (an atomic counter). The
    // tree does not change during the fit, so which walk visits a node changes nothing but the time.
    const std::int32_t m = tree.num_leaves;
    if (m == 0) return;
    const std::int32_t num_internal = tree.num_internal();
    std::unique_ptr<std::atomic<std::uint32_t>[]> arrivals(new std::atomic<std::uint32_t>[m > 1 ? m - 1 : 1]);
#pragma omp parallel num_threads(threads)
    {
#pragma omp for schedule(static) nowait
        for (std::int32_t i = 0; i < num_internal; ++i) arrivals[i].store(0, std::memory_order_relaxed);
#pragma omp for schedule(static)
        for (std::int32_t k = 0; k < m; ++k) {
            if (k + kPrefetchLeaves < m) __builtin_prefetch(&refs.box[tree.leaf_ref[k + kPrefetchLeaves]]);
            fit_leaf(tree, refs, sah, k);
        }
        // The barrier at the end of the loop above publishes the leaves and the cleared counters.
#pragma omp for schedule(static)
        for (std::int32_t i = 0; i < num_internal; ++i) {
            if (!tree.is_leaf(tree.left[i]) || !tree.is_leaf(tree.right[i])) continue;
            std::int32_t node = i;
            for (;;) {
                refit_node(tree, node, sah);
                const std::int32_t p = tree.parent[node];
                if (p < 0) break;
                const std::int32_t sibling = tree.left[p] == node ? tree.right[p] : tree.left[p];
                if (!tree.is_leaf(sibling) && arrivals[p].fetch_add(1, std::memory_order_acq_rel) == 0) break;
                node = p;
            }
        }
    }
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
