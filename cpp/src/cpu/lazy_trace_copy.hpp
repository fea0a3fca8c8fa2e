// The trace copy made on the first ray query rather than in every build: a build that is never traced
// (or traced on the GPU after a device build) does not pay for it. build() keeps a copy of the mesh
// (a sequential copy, several times cheaper than the trace copy's gather of triangles in reference order),
// so that a Bvh stays valid after the caller's arrays are freed.
#pragma once

#include <atomic>
#include <memory>
#include <mutex>

#include "trbvh/bvh.hpp"
#include "trbvh/mesh.hpp"
#include "trbvh/no_init_vector.hpp"

namespace trbvh {

/// Shared by a Bvh and its copies (Bvh::lazy_trace); std::call_once makes the trace copy once.
struct LazyTraceCopy {
    NoInitVector<float> vertices;       ///< the mesh's vertices, freed once the trace copy is made
    NoInitVector<std::uint32_t> faces;  ///< its faces, indexed by Bvh::prim_ids; freed with the vertices
    std::size_t num_vertices = 0;
    int threads = 1;                    ///< threads of the build, also used to make the trace copy
    std::once_flag once;
    TraceCopy copy;
    std::atomic<double> ms{-1.0};       ///< ms that making `copy` took; negative until made

    MeshView mesh() const;
};

namespace cpu {

/// Copies `mesh` (the input as given: Bvh::prim_ids index its faces) for a later trace copy.
std::shared_ptr<LazyTraceCopy> keep_mesh_for_trace(const MeshView& mesh, int threads);

}  // namespace cpu

}  // namespace trbvh
