// The one entry point: build a BVH over a triangle mesh.
#pragma once

#include "trbvh/bvh.hpp"
#include "trbvh/config.hpp"
#include "trbvh/mesh.hpp"

namespace trbvh {

/// Builds a BVH over `mesh` with the builder and parameters of `config` on the CPU (OpenMP).
/// Throws std::invalid_argument on invalid mesh or config.
Bvh build(const MeshView& mesh, const BuildConfig& config);

}  // namespace trbvh
