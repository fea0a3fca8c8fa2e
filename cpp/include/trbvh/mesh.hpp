// Non-owning views of the caller's triangle mesh.
#pragma once

#include <cstddef>
#include <cstdint>

#include "trbvh/core/aabb.hpp"

namespace trbvh {

/// A triangle mesh: `vertices` is V×3 float32, row-major; `faces` is F×3 indices into it, row-major.
/// Indices are read as uint32; int32 meshes pass the same memory with `signed_faces` set, so that
/// validation can report a negative index as such. The arrays need to live only while build() runs: the
/// Bvh it returns keeps its own copy of what it needs.
struct MeshView {
    const float* vertices = nullptr;  ///< x, y, z of vertex v at vertices[3v..3v+2]; may be null if V = 0
    std::size_t num_vertices = 0;     ///< V
    const std::uint32_t* faces = nullptr;  ///< corners of triangle f at faces[3f..3f+2]; may be null if F = 0
    std::size_t num_faces = 0;        ///< F, at most 2^30 - 2 (int32 node and reference ids)
    bool signed_faces = false;        ///< the faces are int32: report indices >= 2^31 as negative

    /// Vertex `v`, unchecked.
    Vec3 vertex(std::uint32_t v) const { return {vertices[3 * v], vertices[3 * v + 1], vertices[3 * v + 2]}; }
    /// Corner `k` (0, 1, 2) of triangle `f`, unchecked.
    std::uint32_t index(std::size_t f, int k) const { return faces[3 * f + k]; }
};

/// The most triangles a BVH can index: its int32 node ids number 2F - 1 nodes.
constexpr std::size_t kMaxTriangles = INT32_MAX / 2 - 1;

/// Checks the arrays (validate_mesh_arrays), then that every coordinate is finite and every index is in
/// range, on `threads` threads (0: all available). Throws std::invalid_argument naming the array and the
/// first bad row.
void validate_mesh(const MeshView& mesh, int threads = 0);

/// Checks the arrays but not their values: a pointer is set wherever its count is nonzero, and there are
/// no more triangles than a BVH can index (int32 node and reference ids). Throws std::invalid_argument.
void validate_mesh_arrays(const MeshView& mesh);

}  // namespace trbvh
