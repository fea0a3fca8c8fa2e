// Triangle pre-splitting (paper §5) on the CPU: the per-triangle split counts s_t = ⌊D·p_t⌋ under the
// budget s_max = ⌊β·m⌋ (§5.1, Eq. 3 and 4 and bisection), then the split tasks that cut each triangle's
// box s_t times along the LBVH's spatial-median planes (§5.2). The math lives in trbvh/core/split.hpp.
#pragma once

#include <cstdint>
#include <vector>

#include "cpu/binary_tree.hpp"
#include "trbvh/mesh.hpp"

namespace trbvh::cpu {

/// The scale factor D of §5.1 for priorities p_t and budget s_max (below INT32_MAX, split_count's cap): the
/// largest D found, such that Σ⌊D·p_t⌋ <= s_max. D_min of Eq. 3 and D_max of Eq. 4 bound it, 6 rounds of
/// bisection refine it as in the paper; further rounds follow only while the count is still more than 1%
/// below s_max (when Eq. 4's bound is too tight or too loose), as long as the interval can shrink, at most
/// 64 rounds in all.
double split_scale(const NoInitVector<float>& priority, std::int64_t s_max, int threads);

/// The references after pre-splitting `triangles` (one per triangle, as triangle_references gives) with
/// budget β: at most ⌊β·m⌋ more than m. The pieces of a triangle follow each other in the depth-first
/// order of its split tree (the part below each plane first), triangles in input order, so the output
/// depends on the input alone, not on the thread count. The result's morton_bounds is the grid the planes
/// were taken from: the unsplit triangles' LBVH grid. A piece that becomes too thin to cut keeps the
/// splits handed to it unused, so the count can fall short of the budget by those.
References presplit(const MeshView& mesh, const References& triangles, float beta, int threads);

}  // namespace trbvh::cpu
