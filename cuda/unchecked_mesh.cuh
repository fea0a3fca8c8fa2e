// Reads of a mesh whose input check has not answered yet: the check's verdict comes at the build's first host
// synchronization, and the kernels before it (the reference boxes, the pre-split) must neither read outside the
// arrays nor let a NaN reach the boxes, whose areas steer the treelet rounds. The build raises before it uses any
// result of a mesh the check refuses.
#pragma once

#include <cstdint>

#include "device_build.hpp"
#include "trbvh/core/aabb.hpp"

namespace trbvh::cuda {

struct UncheckedMesh {
    const float* vertices;
    std::uint32_t num_vertices;  ///< held to UINT32_MAX: no index can reach beyond it
    const std::uint32_t* faces;

    static UncheckedMesh of(const DeviceMeshView& mesh) {
        return {mesh.vertices,
                static_cast<std::uint32_t>(mesh.num_vertices < UINT32_MAX ? mesh.num_vertices : UINT32_MAX),
                mesh.faces};
    }

    /// Vertex v; the origin for an index out of range or a coordinate that is NaN or infinite.
    __device__ Vec3 vertex(std::uint32_t v) const {
        if (v >= num_vertices) return {0.0f, 0.0f, 0.0f};
        const float* p = vertices + 3 * static_cast<std::size_t>(v);
        const Vec3 q{p[0], p[1], p[2]};
        return isfinite(q.x) && isfinite(q.y) && isfinite(q.z) ? q : Vec3{0.0f, 0.0f, 0.0f};
    }
    __device__ void triangle(std::int64_t f, Vec3& a, Vec3& b, Vec3& c) const {
        const std::uint32_t* t = faces + 3 * f;
        a = vertex(t[0]);
        b = vertex(t[1]);
        c = vertex(t[2]);
    }
};

}  // namespace trbvh::cuda
