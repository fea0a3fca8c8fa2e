// The valid triangles of a mesh (BuildConfig::invalid = Skip): a deterministic compaction that every
// builder shares. The builders then see a clean mesh of the valid triangles, numbered 0..n-1 in input
// order, and the build maps the final BVH's prim_ids back to the input's triangle indices.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "trbvh/mesh.hpp"

namespace trbvh {

/// The result of valid_triangles(): which triangles of `input` build() keeps under InvalidTriangles::Skip.
struct ValidTriangles {
    MeshView input;  ///< the mesh as given (a view: it must outlive this object)
    /// The valid rows of input.faces in input order; empty when every triangle is valid (no copy is made).
    std::vector<std::uint32_t> faces;
    /// The input index of each row of `faces`.
    std::vector<std::int32_t> original;
    std::size_t num_skipped = 0;

    /// The mesh of the valid triangles: `input` itself when none was skipped. Its vertices are the input's.
    MeshView mesh() const;

    /// The input index of triangle `k` of mesh().
    std::int32_t original_index(std::int32_t k) const { return num_skipped == 0 ? k : original[k]; }
};

/// Finds the triangles of `mesh` that core/valid_triangle.hpp accepts (indices in range, corners finite;
/// vertices no triangle uses may be anything) and compacts them in input order, the same at any thread
/// count. Throws std::invalid_argument as validate_mesh_arrays does.
ValidTriangles valid_triangles(const MeshView& mesh, int threads);

}  // namespace trbvh
