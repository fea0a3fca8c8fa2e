// The trace copy of a device build's final BVH (cpu::make_trace_copy's arrays, bit for bit), so that it is
// traced where it lies, over the geometry it was built from: made at the first ray query (DeviceBvh::trace()).
#pragma once

#include "device_build.hpp"

namespace trbvh::cuda {

/// Enqueues the making of `out` from the final arrays of `bvh` and the mesh they were built from: each internal
/// node with both children's boxes side by side (pre-order kept, leaves turned into links) and each reference's
/// corners (a zero-area triangle collapsed to its first corner). The tree's depth is the one leaf_collapse left
/// in out.depth; an empty BVH gets 0.
void make_trace_copy(const DeviceBvh& bvh, const DeviceMeshView& mesh, DeviceTrace& out);

/// Keeps a copy of `mesh` (device memory, the build's input as given) in bvh.lazy_trace for the trace copy.
void keep_mesh_for_trace(DeviceBvh& bvh, const DeviceMeshView& mesh);

}  // namespace trbvh::cuda
