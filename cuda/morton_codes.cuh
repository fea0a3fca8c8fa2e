// Stage 1 on the GPU (§3.1): 60-bit Morton codes of the references' doubled centroids on the grid over
// their bounds (or over the grid pre-splitting cut at), with the identity order beside them for the sort.
#pragma once

#include <cstdint>

#include "device_tree.cuh"

namespace trbvh::cuda {

/// Bounds of the references' doubled centroids, as one Aabb in device memory.
DeviceBuffer<Aabb> centroid_bounds(const DeviceReferences& refs);

/// codes[i] = Morton code of reference i on the grid over `grid_bounds` (one device Aabb); order[i] = i.
void morton_codes(const DeviceReferences& refs, const Aabb* grid_bounds, std::uint64_t* codes, std::int32_t* order);

}  // namespace trbvh::cuda
