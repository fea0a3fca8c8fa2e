#include "cuda_check.hpp"
#include "launch.cuh"
#include "stream.hpp"
#include "triangle_references.cuh"

namespace trbvh::cuda {

namespace {

/// Vertex v, or vertex 0 for an index out of range (the input check, whose verdict comes later, refuses
/// such a mesh; until then no kernel may read outside the array).
__device__ Vec3 load_vertex(const float* vertices, std::uint32_t num_vertices, std::uint32_t v) {
    v = v < num_vertices ? v : 0u;
    return {vertices[3 * v], vertices[3 * v + 1], vertices[3 * v + 2]};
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
