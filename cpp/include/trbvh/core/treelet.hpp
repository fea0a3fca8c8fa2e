// Treelet restructuring (§4): form the treelet under a root (§4.1), find its optimal topology by dynamic
// programming (§4.3–4.5), and rebuild it from the same nodes when that lowers C(root). A treelet's leaves
// and everything below them stay untouched; only its n−1 internal nodes are relinked and refitted.
//
// Two forms with bit-identical results: restructure_treelet(warp, ...) is the paper's one-treelet-per-warp
// form, written once for the CPU's EmulatedWarp and for a CUDA warp; restructure_treelet(...) without a
// warp is the same computation on one thread. The CPU backend's fast path (cpu/treelet_optimization.cpp)
// runs the formation and reconstruction of the one-thread form around a DP over 16 treelets at once.
#pragma once

#include <cstdint>

#include "trbvh/core/aabb.hpp"
#include "trbvh/core/sah.hpp"
#include "trbvh/core/schedule.hpp"
#include "trbvh/core/tree_arrays.hpp"
#include "trbvh/core/treelet_dp.hpp"
#include "trbvh/core/treelet_formation.hpp"
#include "trbvh/core/treelet_reconstruction.hpp"
#include "trbvh/core/warp.hpp"

namespace trbvh {

/// Restructures the treelet of n leaves (3 … 8) under `root`, whose subtree must hold at least n
/// references and whose C(root) must be up to date. Writes nothing unless c_opt < C(root) (§4.5).
/// Returns whether the treelet was rewritten.
TRBVH_HD bool restructure_treelet(const TreeArrays& tree, std::int32_t root, int n, const SahParams& sah,
                                  TreeletScratch& sc) {
    TreeletNodes nodes;
    form_treelet(tree, root, n, nodes);
    Aabb box[kMaxTreeletLeaves];
    float cost[kMaxTreeletLeaves];
    std::int32_t count[kMaxTreeletLeaves];
    for (int i = 0; i < n; ++i) {
        box[i] = tree.box[nodes.leaf[i]];
        cost[i] = tree.cost[nodes.leaf[i]];
        count[i] = tree.count[nodes.leaf[i]];
    }
    const float c_opt = optimize_treelet_dp(box, cost, count, n, sah, sc);
    if (!(c_opt < tree.cost[root])) return false;
    TreeletTopology topology;
    reconstruct_treelet(sc, nodes, n, topology);
    write_treelet(tree, nodes, box, topology, sc, n);
    return true;
}

/// The same on a warp, one treelet per warp; `schedule` is make_subset_schedule(n, 32), `sc` a
/// TreeletScratchFor<L> with L ≥ n. `root` holds the root's current children and C(root), as
/// read_treelet_root() reads them. Returns C(root) afterwards in every lane: c_opt if the treelet was
/// rewritten, root.cost if not.
template <class Warp, class Scratch>
TRBVH_HD float restructure_treelet_cost(Warp& w, const TreeArrays& tree, const TreeletRoot& root, int n,
                                        const SubsetSchedule& schedule, const SahParams& sah, Scratch& sc) {
    typename Warp::template Lanes<std::int32_t> leaf, internal;
    typename Warp::template Lanes<Aabb> box;
    typename Warp::template Lanes<float> cost;
    typename Warp::template Lanes<std::int32_t> count;
    form_treelet(w, tree, root, n, leaf, internal, box, cost, count);
    const float c_opt = optimize_treelet_dp(w, box, cost, count, n, schedule, sah, sc);
    if (!(c_opt < root.cost)) return root.cost;
    reconstruct_treelet(w, tree, leaf, internal, sc, n);
    return c_opt;
}

/// restructure_treelet_cost() that returns whether the treelet was rewritten (C(root) went down).
template <class Warp, class Scratch>
TRBVH_HD bool restructure_treelet(Warp& w, const TreeArrays& tree, const TreeletRoot& root, int n,
                                  const SubsetSchedule& schedule, const SahParams& sah, Scratch& sc) {
    return restructure_treelet_cost(w, tree, root, n, schedule, sah, sc) < root.cost;
}

template <class Warp, class Scratch>
TRBVH_HD bool restructure_treelet(Warp& w, const TreeArrays& tree, std::int32_t root, int n,
                                  const SubsetSchedule& schedule, const SahParams& sah, Scratch& sc) {
    return restructure_treelet(w, tree, read_treelet_root(tree, root), n, schedule, sah, sc);
}

}  // namespace trbvh
