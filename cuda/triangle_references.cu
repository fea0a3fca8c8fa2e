#include "cuda_check.hpp"
#include "launch.cuh"
#include "stream.hpp"
#include "triangle_references.cuh"

namespace trbvh::cuda {

namespace {

/// Vertex v; the origin for an index out of range or a coordinate that is NaN or infinite. The input check,
/// whose verdict comes later, refuses such a mesh; until then no kernel may read outside the array, and no
/// NaN may reach the boxes, whose areas steer the treelet rounds.
__device__ Vec3 load_vertex(const float* vertices, std::uint32_t num_vertices, std::uint32_t v) {
    if (v >= num_vertices) return {0.0f, 0.0f, 0.0f};
    const float* p = vertices + 3 * static_cast<std::size_t>(v);
    const Vec3 q{p[0], p[1], p[2]};
    return isfinite(q.x) && isfinite(q.y) && isfinite(q.z) ? q : Vec3{0.0f, 0.0f, 0.0f};
}

__global__ void triangle_boxes(const float* vertices, std::uint32_t num_vertices, const std::uint32_t* faces,
                               std::int64_t num_faces, Aabb* box, std::int32_t* prim) {
    const std::int64_t f = blockIdx.x * static_cast<std::int64_t>(blockDim.x) + threadIdx.x;
    if (f >= num_faces) return;
    const std::uint32_t* t = faces + 3 * f;
    box[f] = triangle_box(load_vertex(vertices, num_vertices, t[0]), load_vertex(vertices, num_vertices, t[1]),
                          load_vertex(vertices, num_vertices, t[2]));
    prim[f] = static_cast<std::int32_t>(f);
}

}  // namespace

DeviceReferences triangle_references(const DeviceMeshView& mesh, bool room_for_tree) {
    DeviceReferences refs{DeviceBuffer<Aabb>((room_for_tree ? 2 : 1) * mesh.num_faces, "reference boxes"),
                          DeviceBuffer<std::int32_t>(mesh.num_faces, "reference triangles"), {}};
    triangle_boxes<<<blocks_for(mesh.num_faces), kBlockSize, 0, backend_stream()>>>(
        mesh.vertices, static_cast<std::uint32_t>(mesh.num_vertices < UINT32_MAX ? mesh.num_vertices : UINT32_MAX),
        mesh.faces, static_cast<std::int64_t>(mesh.num_faces), refs.box.data(), refs.prim.data());
    check_launch("triangle_boxes");
    return refs;
}

}  // namespace trbvh::cuda
