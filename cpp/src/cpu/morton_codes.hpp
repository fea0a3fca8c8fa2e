// Stage 1 (§3.1): 60-bit Morton codes of the references' centroids over the centroids' bounds.
#pragma once

#include <cstdint>
#include <vector>

#include "cpu/binary_tree.hpp"

namespace trbvh::cpu {

/// Bounds of the references' doubled centroids (lo + hi, which needs no rounding).
Aabb centroid_bounds(const References& refs, int threads);

/// The box the Morton grid of `refs` spans: refs.morton_bounds when set, else centroid_bounds.
Aabb morton_grid_bounds(const References& refs, int threads);

std::vector<std::uint64_t> morton_codes(const References& refs, const Aabb& centroid_bounds, int threads);

}  // namespace trbvh::cpu
