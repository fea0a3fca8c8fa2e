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

/// The Morton code of every reference over the grid of `centroid_bounds`; `order` receives 0, 1, …, m−1 (the
/// references' ids, which the sort permutes alongside).
NoInitVector<std::uint64_t> morton_codes(const References& refs, const Aabb& centroid_bounds, NoInitVector<std::int32_t>& order,
                                         int threads);

/// How the CPU computes a code: Fastest takes BMI2's bit deposit where the processor runs it fast (x86-64 with
/// BMI2, AMD Zen 1 and 2 excepted), Portable the shift-and-mask spread of core/morton.hpp. Both give the same codes.
enum class MortonMethod { Fastest, Portable };

/// The codes of n points (x, y, z rows) on the grid over `bounds`, as morton_codes computes them.
void morton_codes_of_points(const float* points, std::int64_t n, const Aabb& bounds, std::uint64_t* codes,
                            MortonMethod method);

/// Whether MortonMethod::Fastest takes the bit deposit on this processor.
bool morton_uses_pdep();

}  // namespace trbvh::cpu
