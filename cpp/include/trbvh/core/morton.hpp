// 60-bit Morton codes (paper §3.1): 20 bits per axis, over the bounds of the primitives' centroids.
// 60 bits instead of the 30 of earlier GPU builders keep the spatial partitioning accurate in scenes of
// large extent (the paper's discussion of Table 3).
#pragma once

#include <cstdint>

#include "trbvh/core/aabb.hpp"

namespace trbvh {

constexpr int kMortonBitsPerAxis = 20;
constexpr int kMortonBits = 3 * kMortonBitsPerAxis;
constexpr std::uint32_t kMortonAxisMax = (1u << kMortonBitsPerAxis) - 1u;

/// Spread the low 21 bits of v so that bit k moves to bit 3k.
TRBVH_HD std::uint64_t morton_spread(std::uint32_t v) {
    std::uint64_t x = v & 0x1fffffu;
    x = (x | (x << 32)) & 0x1f00000000ffffull;
    x = (x | (x << 16)) & 0x1f0000ff0000ffull;
    x = (x | (x << 8)) & 0x100f00f00f00f00full;
    x = (x | (x << 4)) & 0x10c30c30c30c30c3ull;
    x = (x | (x << 2)) & 0x1249249249249249ull;
    return x;
}

/// Interleave three integers of up to 21 bits: x takes bit 3k+2, y bit 3k+1, z bit 3k.
TRBVH_HD std::uint64_t morton_interleave(std::uint32_t x, std::uint32_t y, std::uint32_t z) {
    return (morton_spread(x) << 2) | (morton_spread(y) << 1) | morton_spread(z);
}

/// Grid of 2^20 cells per axis over a box: cell = floor((p - lo) * scale), clamped to [0, 2^20 - 1].
/// scale = 2^20 / extent (0 on an axis of zero extent, where every point falls in cell 0).
struct MortonGrid {
    Vec3 lo;
    Vec3 scale;
};

TRBVH_HD float morton_axis_scale(float lo, float hi) {
    float extent = hi - lo;
    return extent > 0.0f ? 1048576.0f / extent : 0.0f;
}

TRBVH_HD MortonGrid morton_grid(const Aabb& bounds) {
    return {bounds.lo,
            {morton_axis_scale(bounds.lo.x, bounds.hi.x), morton_axis_scale(bounds.lo.y, bounds.hi.y),
             morton_axis_scale(bounds.lo.z, bounds.hi.z)}};
}

TRBVH_HD std::uint32_t morton_quantize(float p, float lo, float scale) {
    float q = (p - lo) * scale;
    if (!(q > 0.0f)) return 0u;  // also catches NaN
    if (q >= 1048575.0f) return kMortonAxisMax;
    return static_cast<std::uint32_t>(q);
}

/// The 60-bit Morton code of a point on the grid.
TRBVH_HD std::uint64_t morton_code(const MortonGrid& g, Vec3 p) {
    return morton_interleave(morton_quantize(p.x, g.lo.x, g.scale.x), morton_quantize(p.y, g.lo.y, g.scale.y),
                             morton_quantize(p.z, g.lo.z, g.scale.z));
}

}  // namespace trbvh
