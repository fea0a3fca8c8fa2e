// The build's last stage on the GPU: the trace copy of the final BVH (cpu::make_trace_copy's arrays, bit for
// bit), so that a device-built BVH is traced where it lies, over the geometry it was built from.
#pragma once

#include "device_build.hpp"

namespace trbvh::cuda {

/// Enqueues the making of bvh.trace from the final arrays of `bvh` and the mesh they were built from: each
/// internal node with both children's boxes side by side (pre-order kept, leaves turned into links) and each
/// reference's corners (a zero-area triangle collapsed to its first corner). The tree's depth is the one
/// leaf_collapse left in bvh.trace.depth; an empty BVH gets 0.
void make_trace_copy(DeviceBvh& bvh, const DeviceMeshView& mesh);

}  // namespace trbvh::cuda
