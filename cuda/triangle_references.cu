#include "cuda_check.hpp"
#include "launch.cuh"
#include "stream.hpp"
#include "triangle_references.cuh"

namespace trbvh::cuda {

namespace {

__device__ Vec3 load_vertex(const float* vertices, std::uint32_t v) {
    return {vertices[3 * v], vertices[3 * v + 1], vertices[3 * v + 2]};
}

__global__ void triangle_boxes(const float* vertices, const std::uint32_t* faces, std::int64_t num_faces,
                               Aabb* box, std::int32_t* prim) {
    const std::int64_t f = blockIdx.x * static_cast<std::int64_t>(blockDim.x) + threadIdx.x;
    if (f >= num_faces) return;
    const std::uint32_t* t = faces + 3 * f;
    box[f] = triangle_box(load_vertex(vertices, t[0]), load_vertex(vertices, t[1]), load_vertex(vertices, t[2]));
    prim[f] = static_cast<std::int32_t>(f);
}

}  // namespace

DeviceReferences triangle_references(const DeviceMeshView& mesh) {
    DeviceReferences refs{DeviceBuffer<Aabb>(mesh.num_faces, "reference boxes"),
                          DeviceBuffer<std::int32_t>(mesh.num_faces, "reference triangles"), {}};
    triangle_boxes<<<blocks_for(mesh.num_faces), kBlockSize, 0, backend_stream()>>>(
        mesh.vertices, mesh.faces, static_cast<std::int64_t>(mesh.num_faces), refs.box.data(), refs.prim.data());
    check_launch("triangle_boxes");
    return refs;
}

}  // namespace trbvh::cuda
