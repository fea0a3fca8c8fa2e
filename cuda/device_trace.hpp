// Ray queries on the GPU: closest hit and any hit over a device copy of a BVH's trace copy
// (trbvh/trace_copy.hpp), in the style of the kernels of Aila & Laine, "Understanding the Efficiency of Ray
// Traversal on GPUs" (HPG 2009), which the paper measures its BVHs with (§6): one node fetch tests both
// children, a while-while loop, one ray per thread. The slab and watertight triangle tests are the CPU's
// (trbvh/core/intersect.hpp), compiled without FMA contraction, and the visiting order is the CPU's, so every
// ray gets the CPU traversal's answer bit for bit. Host-only header: no CUDA headers needed to hold a trace.
#pragma once

#include <cstddef>
#include <cstdint>
#include <limits>

#include "device_bvh.hpp"
#include "device_trace_copy.hpp"
#include "trbvh/bvh.hpp"

namespace trbvh::cuda {

/// Uploads the trace copy a CPU build made (any builder).
DeviceTrace upload_trace(const Bvh& bvh);

/// A batch of rays in device memory: ray i starts at origins + i·origin_stride and points along
/// directions + i·direction_stride (floats). tmin/tmax are per ray (stride in floats, 0 for one shared value)
/// or, where null, tmin_value / tmax_value for every ray.
struct DeviceRays {
    const float* origins = nullptr;
    const float* directions = nullptr;
    std::size_t origin_stride = 3, direction_stride = 3;
    std::size_t count = 0;
    const float* tmin = nullptr;
    const float* tmax = nullptr;
    std::size_t tmin_stride = 0, tmax_stride = 0;
    float tmin_value = 0.0f;
    float tmax_value = std::numeric_limits<float>::infinity();
};

/// Output arrays in device memory, `count` entries each, as trbvh::HitsView: a miss gives t = +inf, prim = -1,
/// u = v = 0; `steps` (optional, null for none) the nodes and leaves each ray visited.
struct DeviceHits {
    float* t = nullptr;
    std::int32_t* prim = nullptr;
    float* u = nullptr;
    float* v = nullptr;
    std::int32_t* steps = nullptr;
};

/// Closest hit of each ray. Runs on the backend's stream and waits for it; returns the kernel's GPU time in ms
/// (CUDA events). Throws std::invalid_argument for a null array of a nonzero batch.
float intersect(const DeviceTrace& trace, const DeviceRays& rays, const DeviceHits& hits);

/// Whether each ray hits anything (1) or not (0), stopping at the first hit; as intersect() otherwise.
float occluded(const DeviceTrace& trace, const DeviceRays& rays, std::uint8_t* out);

}  // namespace trbvh::cuda
