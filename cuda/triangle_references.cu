#include "cuda_check.hpp"
#include "launch.cuh"
#include "stream.hpp"
#include "triangle_references.cuh"
#include "unchecked_mesh.cuh"

namespace trbvh::cuda {

namespace {

__global__ void triangle_boxes(UncheckedMesh mesh, std::int64_t num_faces, Aabb* box, std::int32_t* prim) {
    const std::int64_t f = blockIdx.x * static_cast<std::int64_t>(blockDim.x) + threadIdx.x;
    if (f >= num_faces) return;
    Vec3 a, b, c;
    mesh.triangle(f, a, b, c);
    store_box(box + f, triangle_box(a, b, c));
    prim[f] = static_cast<std::int32_t>(f);
}

}  // namespace

DeviceReferences triangle_references(const DeviceMeshView& mesh, bool room_for_tree) {
    DeviceReferences refs{DeviceBuffer<Aabb>((room_for_tree ? 2 : 1) * mesh.num_faces, "reference boxes"),
                          DeviceBuffer<std::int32_t>(mesh.num_faces, "reference triangles"), {}};
    triangle_boxes<<<blocks_for(mesh.num_faces), kBlockSize, 0, backend_stream()>>>(
        UncheckedMesh::of(mesh), static_cast<std::int64_t>(mesh.num_faces), refs.box.data(), refs.prim.data());
    check_launch("triangle_boxes");
    return refs;
}

}  // namespace trbvh::cuda
