// The trace copy of a BVH in device memory: what the ray kernels (device_trace.hpp) read. Host-only header.
#pragma once

#include <cstdint>

#include "device_memory.hpp"
#include "trbvh/core/traversal.hpp"

namespace trbvh::cuda {

/// The internal nodes in pre-order (node 0 the root; an empty BVH has none), the corners of each reference's
/// triangle in prim_ids order (trbvh/trace_copy.hpp, the same arrays as the CPU's), and prim_ids to map a
/// reference back to the mesh's triangle: the BVH's own array for a device build, `own_prim_ids` for an upload.
/// The stack a ray needs is the tree's depth: known on upload, else computed on the device into `depth` and
/// read down at the first query (stack_size 0 until then), so that a build needs no extra synchronization.
struct DeviceTrace {
    DeviceBuffer<TraceNode> nodes;
    DeviceBuffer<Triangle> triangles;
    const std::int32_t* prim_ids = nullptr;
    DeviceBuffer<std::int32_t> own_prim_ids;
    DeviceBuffer<std::int32_t> depth;
    mutable std::int32_t stack_size = 0;

    std::size_t bytes() const { return nodes.bytes() + triangles.bytes() + own_prim_ids.bytes() + depth.bytes(); }
};

}  // namespace trbvh::cuda
