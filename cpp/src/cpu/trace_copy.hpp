// Makes the trace copy (trbvh/trace_copy.hpp) of a final BVH, on its first ray query (Bvh::trace).
#pragma once

#include "trbvh/bvh.hpp"
#include "trbvh/mesh.hpp"

namespace trbvh::cpu {

/// The internal nodes of `bvh` with both children's boxes side by side (pre-order kept), and the corners of
/// each reference's triangle read from `mesh` in prim_ids order. Works on any builder's final BVH.
TraceCopy make_trace_copy(const Bvh& bvh, const MeshView& mesh, int threads);

}  // namespace trbvh::cpu
