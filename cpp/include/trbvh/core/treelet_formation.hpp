// Treelet formation (§4.1): start from the treelet root and its two children, then repeatedly turn the
// treelet leaf of largest surface area into a treelet internal node (its two children become leaves)
// until there are n leaves. Only internal nodes of the tree can be expanded; the areas come from their own
// array (§4.5) so that no box is fetched.
//
// Order, shared by both forms below and fixed for bit-identical results: internal node j is the j-th node
// expanded (the root is 0); expanding leaf i puts its left child in slot i and its right child in the
// first free slot; among leaves of equal area the lowest slot is expanded.
#pragma once

#include <cstdint>

#include "trbvh/core/schedule.hpp"
#include "trbvh/core/tree_arrays.hpp"
#include "trbvh/core/warp.hpp"

namespace trbvh {

/// A treelet's nodes: leaf[i] for the n leaves, internal[j] for the n−1 internal nodes, root first.
struct TreeletNodes {
    std::int32_t leaf[kMaxTreeletLeaves];
    std::int32_t internal[kMaxTreeletLeaves - 1];
};

/// The formation key of a treelet leaf: its area if it can be expanded, below every area if not.
TRBVH_HD float expansion_key(const TreeArrays& tree, std::int32_t node) {
    return tree.is_leaf(node) ? -1.0f : tree.area[node];
}

/// A treelet being formed on one thread: its nodes so far and the expansion key of each leaf.
struct TreeletFormation {
    TreeletNodes nodes;
    float key[kMaxTreeletLeaves];
    int leaves;
};

/// The first step of formation: the root and its two children.
TRBVH_HD void begin_treelet(const TreeArrays& tree, std::int32_t root, TreeletFormation& f) {
    f.nodes.internal[0] = root;
    f.nodes.leaf[0] = tree.left[root];
    f.nodes.leaf[1] = tree.right[root];
    f.key[0] = expansion_key(tree, f.nodes.leaf[0]);
    f.key[1] = expansion_key(tree, f.nodes.leaf[1]);
    f.leaves = 2;
}

/// One expansion: the leaf of largest area (lowest slot on ties) becomes internal node `leaves − 1`.
TRBVH_HD void grow_treelet(const TreeArrays& tree, TreeletFormation& f) {
    int best = 0;
    for (int i = 1; i < f.leaves; ++i)
        if (f.key[i] > f.key[best]) best = i;
    const std::int32_t node = f.nodes.leaf[best];
    f.nodes.internal[f.leaves - 1] = node;
    f.nodes.leaf[best] = tree.left[node];
    f.nodes.leaf[f.leaves] = tree.right[node];
    f.key[best] = expansion_key(tree, f.nodes.leaf[best]);
    f.key[f.leaves] = expansion_key(tree, f.nodes.leaf[f.leaves]);
    ++f.leaves;
}

/// Forms the treelet under `root` (an internal node with at least n references below it) on one thread.
TRBVH_HD void form_treelet(const TreeArrays& tree, std::int32_t root, int n, TreeletNodes& out) {
    TreeletFormation f;
    begin_treelet(tree, root, f);
    while (f.leaves < n) grow_treelet(tree, f);
    out = f.nodes;
}

/// The same formation on a warp, one node per lane (§4.5): lane i holds leaf i, lane j internal node j;
/// the leaf to expand is found by a max-reduction and a ballot for the lowest lane holding the maximum.
template <class Warp>
TRBVH_HD void form_treelet(Warp& w, const TreeArrays& tree, std::int32_t root, int n,
                           typename Warp::template Lanes<std::int32_t>& leaf,
                           typename Warp::template Lanes<std::int32_t>& internal) {
    typename Warp::template Lanes<float> key;
    const std::int32_t root_left = tree.left[root], root_right = tree.right[root];
    w.for_each_lane([&](int lane) {
        internal[lane] = lane == 0 ? root : -1;
        leaf[lane] = lane == 0 ? root_left : (lane == 1 ? root_right : -1);
        key[lane] = leaf[lane] >= 0 ? expansion_key(tree, leaf[lane]) : -1.0f;
    });
    typename Warp::template Lanes<bool> is_best;
    for (int leaves = 2; leaves < n; ++leaves) {
        const typename Warp::template Lanes<float> best_key = w.reduce_max(key, Warp::kWidth);
        w.for_each_lane([&](int lane) { is_best[lane] = lane < leaves && key[lane] == best_key[lane]; });
        // No lane holds the maximum only when a key is NaN (a NaN box the input check rejects after the fact
        // on a GPU): lane 0 then keeps every index inside the tree.
        const std::uint32_t votes = w.ballot(is_best);
        const int best = votes != 0 ? lowest_lane(votes) : 0;
        const std::int32_t node = w.broadcast(leaf, best);
        const std::int32_t node_left = tree.left[node], node_right = tree.right[node];
        w.for_each_lane([&](int lane) {
            if (lane == leaves - 1) internal[lane] = node;
            if (lane == best || lane == leaves) {
                leaf[lane] = lane == best ? node_left : node_right;
                key[lane] = expansion_key(tree, leaf[lane]);
            }
        });
    }
}

}  // namespace trbvh
