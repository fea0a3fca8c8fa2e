// Reconstruction of the optimal treelet from p_opt (§4.5): expand the full set top-down the way formation
// expanded the root, reusing the identities of the original internal nodes for the new ones, then write
// the nodes back with their boxes, N and C refitted up to the treelet root.
//
// Order, fixed for bit-identical results: new internal node j (slot j) is the j-th subset expanded,
// breadth first from the root (slot 0, so the root keeps its id and its parent's link stays valid), and
// takes the id of the j-th internal node formed; left child first. Every value written is what a
// bottom-up refit of the new subtree gives: the box is the union of the slot's leaves (in leaf order),
// the area its half area, N and C the DP's N(s) and c_opt[s] (treelet_dp.hpp makes those exact).
#pragma once

#include <cstdint>

#include "trbvh/core/aabb.hpp"
#include "trbvh/core/tree_arrays.hpp"
#include "trbvh/core/treelet_dp.hpp"
#include "trbvh/core/treelet_formation.hpp"
#include "trbvh/core/warp.hpp"

namespace trbvh {

/// The new topology: slot j is internal node nodes.internal[j] over the leaves `subset[j]`.
struct TreeletTopology {
    std::uint32_t subset[kMaxTreeletLeaves - 1];
    std::int32_t left[kMaxTreeletLeaves - 1];
    std::int32_t right[kMaxTreeletLeaves - 1];
};

/// Reads the optimal tree out of p_opt on one thread. `dp` is a TreeletScratch or any type with the same
/// partition_of(s) / cost_of(s) / count_of(s) readers (the CPU's batched DP has one per lane).
template <class DpResult>
TRBVH_HD void reconstruct_treelet(const DpResult& dp, const TreeletNodes& nodes, int n, TreeletTopology& out) {
    out.subset[0] = (1u << n) - 1u;
    int next = 1;
    for (int j = 0; j < n - 1; ++j) {
        const std::uint32_t s = out.subset[j];
        const std::uint32_t child[2] = {dp.partition_of(s), s ^ dp.partition_of(s)};
        std::int32_t id[2];
        for (int side = 0; side < 2; ++side) {
            if ((child[side] & (child[side] - 1)) == 0) {
                id[side] = nodes.leaf[lowest_lane(child[side])];
            } else {
                out.subset[next] = child[side];
                id[side] = nodes.internal[next++];
            }
        }
        out.left[j] = id[0];
        out.right[j] = id[1];
    }
}

/// Writes the new internal nodes of a one-thread reconstruction into the tree.
template <class DpResult>
TRBVH_HD void write_treelet(const TreeArrays& tree, const TreeletNodes& nodes, const Aabb* leaf_box,
                            const TreeletTopology& topology, const DpResult& dp, int n) {
    for (int j = 0; j < n - 1; ++j) {
        const std::int32_t v = nodes.internal[j];
        const std::uint32_t s = topology.subset[j];
        Aabb b = Aabb::empty();
        for (std::uint32_t rest = s; rest != 0; rest &= rest - 1) b.grow(leaf_box[lowest_lane(rest)]);
        tree.left[v] = topology.left[j];
        tree.right[v] = topology.right[j];
        tree.parent[topology.left[j]] = v;
        tree.parent[topology.right[j]] = v;
        tree.box[v] = b;
        tree.area[v] = b.half_area();
        tree.count[v] = dp.count_of(s);
        tree.cost[v] = dp.cost_of(s);
    }
}

/// Reconstruction and write-back on a warp: the expansion is uniform (every lane follows it and lane j
/// records slot j), and lane j writes node j with the box the DP united for its subset (in leaf order,
/// as write_treelet() unites it).
template <class Warp, class Scratch>
TRBVH_HD void reconstruct_treelet(Warp& w, const TreeArrays& tree,
                                  const typename Warp::template Lanes<std::int32_t>& leaf,
                                  const typename Warp::template Lanes<std::int32_t>& internal, const Scratch& sc,
                                  int n) {
    typename Warp::template Lanes<std::uint32_t> subset;
    typename Warp::template Lanes<std::int32_t> left, right;
    w.for_each_lane([&](int lane) { subset[lane] = lane == 0 ? (1u << n) - 1u : 0u; });
    int next = 1;
    for (int j = 0; j < n - 1; ++j) {
        const std::uint32_t s = w.broadcast(subset, j);
        const std::uint32_t child[2] = {sc.partition[s], s ^ sc.partition[s]};
        std::int32_t id[2];
        int slot[2] = {-1, -1};
        for (int side = 0; side < 2; ++side) {
            if ((child[side] & (child[side] - 1)) == 0) {
                id[side] = w.broadcast(leaf, lowest_lane(child[side]));
            } else {
                slot[side] = next;
                id[side] = w.broadcast(internal, next++);
            }
        }
        w.for_each_lane([&](int lane) {
            if (lane == j) {
                left[lane] = id[0];
                right[lane] = id[1];
            }
            if (lane == slot[0]) subset[lane] = child[0];
            if (lane == slot[1]) subset[lane] = child[1];
        });
    }
    w.for_each_lane([&](int lane) {
        if (lane >= n - 1) return;
        const std::int32_t v = internal[lane];
        const Aabb box = sc.box_at(subset_box_slot(subset[lane], n));
        tree.left[v] = left[lane];
        tree.right[v] = right[lane];
        tree.parent[left[lane]] = v;
        tree.parent[right[lane]] = v;
        store_box(tree.box + v, box);
        tree.area[v] = box.half_area();
        tree.count[v] = sc.count[subset[lane]];
        tree.cost[v] = sc.cost[subset[lane]];
    });
}

}  // namespace trbvh
