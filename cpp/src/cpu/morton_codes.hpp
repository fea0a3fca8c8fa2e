// Stage 1 (§3.1): 60-bit Morton codes of the references' centroids over the centroids' bounds.
#pragma once

#include <cstdint>
#include <vector>

#include "cpu/binary_tree.hpp"

namespace trbvh::cpu {

/// Bounds of the references' doubled centroids (lo + hi, which needs no rounding).
Aabb centroid_bounds(const References& refs, int threads);

std::vector<std::uint64_t> morton_codes(const References& refs, const Aabb& centroid_bounds, int threads);

}  // namespace trbvh::cpu
