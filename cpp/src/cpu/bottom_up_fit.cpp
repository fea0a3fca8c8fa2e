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
    // bottom_up_traversal's walks (Karras 2012 §4), with one shortcut: an internal node whose children are
    // both leaves is visited by its left leaf's walk right after both leaves, without touching its counter,
    // and its right leaf's walk does nothing. The tree does not change during the fit, so which walk visits
    // a node changes nothing but the time.
    const std::int32_t m = tree.num_leaves;
    if (m == 0) return;
    if (m == 1) {
        fit_leaf(tree, refs, sah, 0);
        return;
    }
    std::unique_ptr<std::atomic<std::uint32_t>[]> arrivals(new std::atomic<std::uint32_t>[m - 1]);
#pragma omp parallel num_threads(threads)
    {
#pragma omp for schedule(static)
        for (std::int32_t i = 0; i < m - 1; ++i) arrivals[i].store(0, std::memory_order_relaxed);
#pragma omp for schedule(static)
        for (std::int32_t k = 0; k < m; ++k) {
            if (k + kPrefetchLeaves < m) __builtin_prefetch(&refs.box[tree.leaf_ref[k + kPrefetchLeaves]]);
            const std::int32_t node = tree.leaf_node(k);
            std::int32_t p = tree.parent[node];
            const std::int32_t l = tree.left[p], r = tree.right[p];
            const bool pair = tree.is_leaf(l) && tree.is_leaf(r);
            if (pair && node == r) continue;  // the left leaf's walk visits this leaf and the parent
            fit_leaf(tree, refs, sah, k);
            if (pair) {
                fit_leaf(tree, refs, sah, r - tree.num_internal());
                refit_node(tree, p, sah);
                p = tree.parent[p];
            }
            while (p >= 0) {
                if (arrivals[p].fetch_add(1, std::memory_order_acq_rel) == 0) break;
                refit_node(tree, p, sah);
                p = tree.parent[p];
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
