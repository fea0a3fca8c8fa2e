#include <cstdint>
#include <stdexcept>
#include <string>

#include "cuda_check.hpp"
#include "device_address.hpp"
#include "launch.cuh"
#include "stream.hpp"
#include "trbvh/mesh.hpp"
#include "validate_device_mesh.cuh"

namespace trbvh::cuda {

namespace {

using Row = unsigned long long;
constexpr Row kNoRow = ~0ull;

__global__ void find_first_bad_rows(const float* vertices, Row num_vertices, const std::uint32_t* faces,
                                    Row num_faces, Row* first_bad) {
    const Row i = blockIdx.x * static_cast<Row>(blockDim.x) + threadIdx.x;
    if (i < num_vertices) {
        const float* p = vertices + 3 * i;
        if (!(isfinite(p[0]) && isfinite(p[1]) && isfinite(p[2]))) atomicMin(&first_bad[0], i);
    }
    if (i < num_faces) {
        const std::uint32_t* f = faces + 3 * i;
        if (f[0] >= num_vertices || f[1] >= num_vertices || f[2] >= num_vertices) atomicMin(&first_bad[1], i);
    }
}

template <class T>
void copy_row(T* dst, const T* src, Row row) {
    check(cudaMemcpyAsync(dst, src + 3 * row, 3 * sizeof(T), cudaMemcpyDeviceToHost, backend_stream()),
          "reading a bad input row");
    synchronize("reading a bad input row");
}

}  // namespace

InputCheck::InputCheck(const DeviceMeshView& mesh) : mesh_(mesh) {
    if (mesh.num_faces > kMaxTriangles)
        throw std::invalid_argument("faces: " + std::to_string(mesh.num_faces) +
                                    " triangles exceed the supported maximum of " + std::to_string(kMaxTriangles));
    require_device_readable(mesh.vertices, mesh.num_vertices, "vertices");
    require_device_readable(mesh.faces, mesh.num_faces, "faces");
    Row* result = reinterpret_cast<Row*>(pinned_words() + kPinnedInputCheck);
    // A build that threw before its first synchronization may still have a copy into these words queued.
    synchronize("input validation");
    result[0] = result[1] = kNoRow;
    const Row rows = mesh.num_vertices > mesh.num_faces ? mesh.num_vertices : mesh.num_faces;
    if (rows == 0) return;
    DeviceBuffer<Row> first_bad(2, "input validation");
    check(cudaMemsetAsync(first_bad.data(), 0xff, first_bad.bytes(), backend_stream()), "input validation");
    find_first_bad_rows<<<blocks_for(rows), kBlockSize, 0, backend_stream()>>>(
        mesh.vertices, mesh.num_vertices, mesh.faces, mesh.num_faces, first_bad.data());
    check_launch("find_first_bad_rows");
    check(cudaMemcpyAsync(result, first_bad.data(), first_bad.bytes(), cudaMemcpyDeviceToHost, backend_stream()),
          "input validation");
}

void InputCheck::raise_if_bad() const {
    const Row* bad = reinterpret_cast<const Row*>(pinned_words() + kPinnedInputCheck);
    const DeviceMeshView& mesh = mesh_;
    if (bad[0] != kNoRow) {
        float p[3];
        copy_row(p, mesh.vertices, bad[0]);
        throw std::invalid_argument("vertices: row " + std::to_string(bad[0]) + " is not finite (" +
                                    std::to_string(p[0]) + ", " + std::to_string(p[1]) + ", " +
                                    std::to_string(p[2]) + ")");
    }
    if (bad[1] != kNoRow) {
        std::uint32_t f[3];
        copy_row(f, mesh.faces, bad[1]);
        const std::uint64_t limit = mesh.num_vertices;
        const int col = f[0] >= limit ? 0 : (f[1] >= limit ? 1 : 2);
        const bool negative = mesh.signed_faces && static_cast<std::int32_t>(f[col]) < 0;
        const std::string value =
            mesh.signed_faces ? std::to_string(static_cast<std::int32_t>(f[col])) : std::to_string(f[col]);
        throw std::invalid_argument("faces: row " + std::to_string(bad[1]) + " has " +
                                    (negative ? "negative index " : "index ") + value +
                                    (negative ? "" : " out of range for " + std::to_string(mesh.num_vertices) +
                                                         " vertices"));
    }
}

}  // namespace trbvh::cuda
