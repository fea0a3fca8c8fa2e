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

#include "trbvh/core/aabb.hpp"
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

/// What the warp form reads of a node when it becomes a treelet leaf, all at once: its expansion key, its
/// children (used if it is expanded later) and its box, C and N (used if it stays a leaf). Each expansion
/// then waits for one round of reads, not two (the children's ids, then their areas). A tree leaf's
/// children are itself, so that even a NaN key, which can make formation expand one (a NaN box the input
/// check rejects after the fact on a GPU), keeps every index inside the tree.
struct TreeletLeafRead {
    std::int32_t left, right;
    float key;
    Aabb box;
    float cost;
    std::int32_t count;
};

TRBVH_HD TreeletLeafRead read_treelet_leaf(const TreeArrays& tree, std::int32_t node) {
    const bool internal = !tree.is_leaf(node);
    return {internal ? tree.left[node] : node, internal ? tree.right[node] : node, expansion_key(tree, node),
            load_box(tree.box + node), tree.cost[node], tree.count[node]};
}

/// What a treelet's formation and restructuring need of its root, which the GPU's bottom-up walk already
/// holds in registers when it hands the root to its warp (§4.6): its id, its children and C(root).
struct TreeletRoot {
    std::int32_t node, left, right;
    float cost;
};

TRBVH_HD TreeletRoot read_treelet_root(const TreeArrays& tree, std::int32_t node) {
    return {node, tree.left[node], tree.right[node], tree.cost[node]};
}

/// The same formation on a warp, one node per lane (§4.5): lane i holds leaf i, lane j internal node j;
/// the leaf to expand is found by a max-reduction over the lanes that can hold leaves and a ballot for the
/// lowest lane holding the maximum. Lanes below n end with their leaf's box, C and N in `box`, `cost` and
/// `count`.
template <class Warp>
TRBVH_HD void form_treelet(Warp& w, const TreeArrays& tree, const TreeletRoot& root, int n,
                           typename Warp::template Lanes<std::int32_t>& leaf,
                           typename Warp::template Lanes<std::int32_t>& internal,
                           typename Warp::template Lanes<Aabb>& box, typename Warp::template Lanes<float>& cost,
                           typename Warp::template Lanes<std::int32_t>& count) {
    typename Warp::template Lanes<float> key;
    typename Warp::template Lanes<std::int32_t> child_left, child_right;
    const auto hold = [&](int lane, std::int32_t node) {
        const TreeletLeafRead r = read_treelet_leaf(tree, node);
        leaf[lane] = node;
        child_left[lane] = r.left;
        child_right[lane] = r.right;
        key[lane] = r.key;
        box[lane] = r.box;
        cost[lane] = r.cost;
        count[lane] = r.count;
    };
    w.for_each_lane([&](int lane) {
        internal[lane] = lane == 0 ? root.node : -1;
        leaf[lane] = -1;
        key[lane] = -1.0f;
        if (lane < 2) hold(lane, lane == 0 ? root.left : root.right);
    });
    typename Warp::template Lanes<bool> is_best;
    for (int leaves = 2; leaves < n; ++leaves) {
        // Lanes from `leaves` up hold key −1, which no key of a lane in use is below, and leaves < n ≤
        // kMaxTreeletLeaves: the maximum over the first kMaxTreeletLeaves lanes is the maximum over all.
        const typename Warp::template Lanes<float> best_key = w.reduce_max(key, kMaxTreeletLeaves);
        w.for_each_lane([&](int lane) { is_best[lane] = lane < leaves && key[lane] == best_key[lane]; });
        // No lane holds the maximum only when a key is NaN: lane 0 is then expanded.
        const std::uint32_t votes = w.ballot(is_best);
        const int best = votes != 0 ? lowest_lane(votes) : 0;
        const std::int32_t node = w.broadcast(leaf, best);
        const std::int32_t node_left = w.broadcast(child_left, best), node_right = w.broadcast(child_right, best);
        w.for_each_lane([&](int lane) {
            if (lane == leaves - 1) internal[lane] = node;
            if (lane == best || lane == leaves) hold(lane, lane == best ? node_left : node_right);
        });
    }
}

}  // namespace trbvh
