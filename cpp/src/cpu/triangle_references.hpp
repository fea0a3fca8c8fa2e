// Stage 0: one reference (box + triangle id) per input triangle.
#pragma once

#include "cpu/binary_tree.hpp"
#include "trbvh/mesh.hpp"

namespace trbvh::cpu {

/// The references of `mesh`, with morton_bounds set to their doubled centroids' bounds.
References triangle_references(const MeshView& mesh, int threads);

}  // namespace trbvh::cpu
