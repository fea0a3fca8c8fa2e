// The one entry point: build a BVH over a triangle mesh.
#pragma once

#include "trbvh/bvh.hpp"
#include "trbvh/config.hpp"
#include "trbvh/mesh.hpp"

namespace trbvh {

/// Builds a BVH over `mesh` with the builder and parameters of `config` on the CPU (OpenMP).
/// Throws std::invalid_argument on an invalid config, on null arrays with nonzero counts (validate_mesh_arrays),
/// and on a non-finite vertex or an index out of range unless config.invalid is Skip, which leaves the
/// triangles concerned out of the BVH (Bvh::num_skipped) while prim ids stay the input's triangle indices.
Bvh build(const MeshView& mesh, const BuildConfig& config);

}  // namespace trbvh
