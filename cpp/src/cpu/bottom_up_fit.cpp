#include "cpu/bottom_up_fit.hpp"

#include <stdexcept>
#include <vector>

#include "cpu/bottom_up_traversal.hpp"

namespace trbvh::cpu {

namespace {

/// Leaves ahead whose reference box is prefetched: the boxes are read in sorted order, scattered in memory.
constexpr std::int32_t kPrefetchLeaves = 16;

/// Subtrees over fewer leaves than this are fitted by one walk each.
constexpr std::int32_t kSubtreeLeaves = 4096;

/// An internal node and the leaves [first, last] below it.
struct Range {
    std::int32_t node, first, last;
};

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

/// Fits the internal nodes of the subtree under internal node `root`, children before parents: a node is
/// pushed once on the way down (its id) and once more to be fitted (its id complemented).
void fit_subtree(BinaryTree& tree, const SahParams& sah, std::int32_t root, std::vector<std::int32_t>& walk) {
    walk.assign(1, root);
    while (!walk.empty()) {
        const std::int32_t v = walk.back();
        walk.pop_back();
        if (v < 0) {
            refit_node(tree, ~v, sah);
            continue;
        }
        walk.push_back(~v);
        const std::int32_t l = tree.left[v], r = tree.right[v];
        if (!tree.is_leaf(r)) walk.push_back(r);
        if (!tree.is_leaf(l)) walk.push_back(l);
    }
}

}  // namespace

void bottom_up_fit(BinaryTree& tree, const References& refs, const SahParams& sah, int threads) {
    // The nodes are fitted children first by depth-first walks rather than Karras 2012's walks from the
    // leaves (§4): the tree's numbering (binary_tree.hpp) places the nodes of a subtree over the leaves
    // [first, last] at ids in [first, last] (internal) and m-1+[first, last] (leaves), so a walk stays
    // inside one small stretch of each array, and needs no counters. The nodes over at least
    // kSubtreeLeaves leaves (the top of the tree) are found top-down and fitted last, in the reverse of
    // that order; the subtrees below them are fitted in parallel, each its leaves first and then one walk,
    // while they are in the cache. The tree does not change during the fit, so who fits a node changes
    // nothing but the time.
    const std::int32_t m = tree.num_leaves;
    if (m == 0) return;
    if (!tree.range_numbered) throw std::logic_error("bottom_up_fit: the tree is not numbered by leaf ranges");
    if (m == 1) {
        fit_leaf(tree, refs, sah, 0);
        return;
    }
    std::vector<std::int32_t> top;  // internal nodes over at least kSubtreeLeaves leaves, parents first
    std::vector<Range> subtrees;    // the subtrees below them
    std::vector<Range> pending{{0, 0, m - 1}};
    while (!pending.empty()) {
        const Range r = pending.back();
        pending.pop_back();
        if (r.last - r.first + 1 < kSubtreeLeaves) {
            subtrees.push_back(r);
            continue;
        }
        top.push_back(r.node);
        const std::int32_t l = tree.left[r.node], rt = tree.right[r.node];
        const std::int32_t split = tree.is_leaf(l) ? l - tree.num_internal() : l;  // the left child's last leaf
        pending.push_back({l, r.first, split});
        pending.push_back({rt, split + 1, r.last});
    }
    const std::int64_t num_subtrees = static_cast<std::int64_t>(subtrees.size());
#pragma omp parallel num_threads(threads)
    {
        std::vector<std::int32_t> walk;
#pragma omp for schedule(dynamic, 1)
        for (std::int64_t t = 0; t < num_subtrees; ++t) {
            const Range r = subtrees[t];
            for (std::int32_t k = r.first; k <= r.last; ++k) {
                if (k + kPrefetchLeaves <= r.last) __builtin_prefetch(&refs.box[tree.leaf_ref[k + kPrefetchLeaves]]);
                fit_leaf(tree, refs, sah, k);
            }
            if (!tree.is_leaf(r.node)) fit_subtree(tree, sah, r.node, walk);
        }
    }
    for (auto it = top.rbegin(); it != top.rend(); ++it) refit_node(tree, *it, sah);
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
