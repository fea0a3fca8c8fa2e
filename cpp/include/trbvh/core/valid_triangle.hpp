// Which input triangles a BVH can hold: those whose three indices point into the vertex array and whose
// nine coordinates are finite. Written once for host and device (TRBVH_HD), so that the CPU's compaction
// of the valid triangles (trbvh/valid_triangles.hpp) and a GPU one decide alike.
#pragma once

#include <cstdint>

#include "trbvh/core/hd.hpp"

namespace trbvh {

/// Whether triangle `face` (3 indices) of a mesh with `num_vertices` rows of 3 floats at `vertices` is
/// valid. With `signed_indices` the indices are int32 read as uint32, and a negative one is invalid
/// however many vertices there are.
TRBVH_HD bool triangle_is_valid(const float* vertices, std::uint64_t num_vertices, const std::uint32_t* face,
                                bool signed_indices) {
    for (int k = 0; k < 3; ++k) {
        const std::uint32_t index = face[k];
        if (index >= num_vertices || (signed_indices && static_cast<std::int32_t>(index) < 0)) return false;
    }
    for (int k = 0; k < 3; ++k) {
        const float* p = vertices + 3 * static_cast<std::uint64_t>(face[k]);
        // x − x is 0 for a finite x and NaN for ±inf or NaN (no <cmath>, so that device code shares it).
        if (!(p[0] - p[0] == 0.0f && p[1] - p[1] == 0.0f && p[2] - p[2] == 0.0f)) return false;
    }
    return true;
}

}  // namespace trbvh
