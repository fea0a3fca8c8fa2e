// The intermediate BVH that every CPU builder produces and the leaf collapse consumes (§3.1): a full
// binary tree with exactly one triangle reference per leaf.
//
// Node ids: internal nodes in [0, m-1) with the root at 0; leaf k at m-1+k, k in [0, m). For m = 1 the
// root is the single leaf (id 0). Every builder numbers by leaf ranges, as Karras 2012 does (§4): an
// internal node over the leaves [first, last] split after leaf g has its left child at id g and its right
// child at id g+1 (their leaf ids where a child is one leaf), so the internal nodes under it have ids in
// [first, last]. The treelet rounds (§4) keep the ids but not this order.
//
// Beside the topology each node carries its box, its half surface area (kept in its own array, as §4.5
// does for treelet formation), N(n) and C(n) of Eq. 2, and the size of its subtree once the leaf collapse
// has turned every subtree where Eq. 2 picks the leaf case into one leaf: the collapse's plan, kept up to
// date by the fit and the treelet rounds so that the collapse needs no pass of its own to find it.
#pragma once

#include <cstdint>
#include <vector>

#include "trbvh/no_init_vector.hpp"
#include "trbvh/core/aabb.hpp"

namespace trbvh::cpu {

/// Triangle references: the boxes a builder partitions. Without splitting there is one per triangle;
/// pre-splitting (§5) makes several boxes point at one triangle.
struct References {
    NoInitVector<Aabb> box;
    NoInitVector<std::int32_t> prim;
    /// The box (over doubled centroids) the LBVH's Morton grid spans; empty means the bounds of these
    /// references' doubled centroids. Pre-splitting sets it to the grid whose planes it cut at (§5.2).
    Aabb morton_bounds = Aabb::empty();

    std::size_t size() const { return box.size(); }
};

struct BinaryTree {
    std::int32_t num_leaves = 0;
    NoInitVector<std::int32_t> left, right; ///< children of the internal nodes, size m-1
    NoInitVector<std::int32_t> parent;     ///< size 2m-1; -1 at the root
    NoInitVector<Aabb> box;                ///< size 2m-1
    NoInitVector<float> area;              ///< half surface area of box, size 2m-1
    NoInitVector<std::int32_t> count;      ///< N(n): references in the subtree
    NoInitVector<std::int32_t> final_size;  ///< nodes of the subtree after the leaf collapse (§3.1); 1 where Eq. 2 picks the leaf case
    NoInitVector<float> cost;              ///< C(n): Eq. 2
    NoInitVector<std::int32_t> leaf_ref;   ///< reference of leaf k, size m
    /// Whether the ids follow the leaf ranges (above): set by the builders once every node is linked,
    /// cleared by resize() and by the treelet rounds.
    bool range_numbered = false;

    std::int32_t num_nodes() const { return num_leaves > 0 ? 2 * num_leaves - 1 : 0; }
    std::int32_t num_internal() const { return num_leaves > 0 ? num_leaves - 1 : 0; }
    bool is_leaf(std::int32_t node) const { return node >= num_internal(); }
    std::int32_t leaf_node(std::int32_t k) const { return num_internal() + k; }

    /// Sizes every array for m leaves. Only the root's parent (-1) is set: the builder links every node
    /// and the fit (bottom_up_fit) sets every box, area, N, C and final size.
    void resize(std::int32_t m);
};

}  // namespace trbvh::cpu
