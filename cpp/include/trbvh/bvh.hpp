// The final BVH, the output of every builder.
//
// Layout: nodes in depth-first pre-order, node 0 the root, so a left child always sits right after its
// parent. For node i:
//   box[i]            its bounds;
//   left[i], right[i] child node ids, -1 for a leaf;
//   prim_start[i], prim_count[i]
//                     for a leaf, the range [prim_start, prim_start + prim_count) of prim_ids; for an
//                     internal node, the range covering its whole subtree and prim_count = 0.
// prim_ids holds one triangle id per reference, leaves' ranges in left-to-right order. Without splitting
// each triangle appears exactly once. The order is fixed by the tree alone (no atomic counter decides
// it), so the same input and config give identical arrays at any thread count.
// An empty mesh gives a BVH with no nodes.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "trbvh/config.hpp"
#include "trbvh/core/aabb.hpp"
#include "trbvh/no_init_vector.hpp"
#include "trbvh/trace_copy.hpp"

namespace trbvh {

struct LazyTraceCopy;  // cpu/lazy_trace_copy.hpp: the mesh copy kept by build() and the trace copy made from it

/// The final BVH in the layout above, with what ray queries read (trace) and the build's statistics.
/// The arrays are std::vectors whose allocator leaves new elements unset (trbvh/no_init_vector.hpp).
/// A Bvh owns all its data (the caller's mesh may be freed after build()); a const Bvh may be traced from
/// several threads at once.
struct Bvh {
    NoInitVector<Aabb> box;  ///< bounds of each node
    NoInitVector<std::int32_t> left, right;  ///< child node ids, -1 for a leaf
    NoInitVector<std::int32_t> prim_start, prim_count;  ///< each node's range of prim_ids; count 0 if internal
    NoInitVector<std::int32_t> prim_ids;  ///< the input triangle of each reference, leaves left to right

    SahParams sah{};  ///< the Ci and Ct the build used (Eq. 1, 2), and sah_cost() reports with
    std::string builder;  ///< builder_name() of the builder that made the hierarchy
    std::size_t num_triangles = 0;  ///< the triangles the BVH holds: the input's, less those skipped
    std::size_t num_skipped = 0;  ///< invalid triangles left out (BuildConfig::invalid = Skip)
    std::size_t num_split_references = 0;  ///< the builder's input: triangles plus pre-split pieces (§5)
    std::map<std::string, double> stage_ms;  ///< wall time of each build stage
    /// Set by build(): a copy of the mesh, from which the first ray query makes the trace copy. Copies of a
    /// Bvh share it, and with it the one trace copy made.
    std::shared_ptr<LazyTraceCopy> lazy_trace;

    /// What ray queries read (trbvh/trace.hpp): node boxes and triangles, made from this Bvh's arrays and
    /// build()'s mesh copy on the first call (which then frees the mesh copy) and kept. Safe to call from
    /// several threads at once; the arrays must not change before it has been called. Empty for a Bvh that
    /// build() did not make.
    const TraceCopy& trace() const;
    /// Wall time in ms that making the trace copy took, or a negative value while it has not been made.
    double trace_copy_ms() const;

    std::size_t num_nodes() const { return box.size(); }
    /// Sizes box, left, right, prim_start and prim_count for n nodes, new elements unset.
    void resize_nodes(std::size_t n);
    bool is_leaf(std::int32_t node) const { return left[node] < 0; }
    std::size_t num_leaves() const;
    int depth() const;  ///< edges on the longest root-to-leaf path (0 for a single leaf or none)

    /// Eq. 1 over this tree: Ci·ΣA(internal)/A(root) + Ct·ΣA(leaf)·N(leaf)/A(root), in double precision.
    /// When the root has zero area every ratio is taken as 1.
    double sah_cost() const;
};

}  // namespace trbvh
