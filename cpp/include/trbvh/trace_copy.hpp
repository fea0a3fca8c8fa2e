// The trace copy of a BVH: what ray queries read, made on the first query (Bvh::trace) from the final BVH
// and the copy of the mesh that build() keeps, so that a Bvh stays valid after the caller's arrays are freed.
#pragma once

#include <cstdint>
#include <vector>

#include "trbvh/core/traversal.hpp"
#include "trbvh/no_init_vector.hpp"

namespace trbvh {

/// Made by Bvh::trace() (never by hand); read by intersect() and occluded().
struct TraceCopy {
    /// The internal nodes in pre-order, node 0 the root (core/traversal.hpp). A BVH whose root is a leaf
    /// gets one node holding that leaf and an empty box; an empty BVH gets none.
    NoInitVector<TraceNode> nodes;
    /// The corners of each reference's triangle, in the order of Bvh::prim_ids. A triangle of zero area
    /// is stored as the point of its first corner, which the watertight test never hits.
    NoInitVector<Triangle> triangles;
    /// Stack entries a traversal needs: the depth of the tree, at least 1.
    std::int32_t stack_size = 0;
};

}  // namespace trbvh
