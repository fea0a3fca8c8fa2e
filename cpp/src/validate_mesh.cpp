// Input validation of the public API: a clear std::invalid_argument naming the array and the first bad
// row, never a crash or a silently wrong BVH.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "cpu/parallel.hpp"
#include "trbvh/mesh.hpp"

namespace trbvh {

namespace {

template <class BadRow>
std::int64_t first_bad_row(std::int64_t rows, int threads, BadRow bad) {
    std::int64_t first = rows;
#pragma omp parallel for num_threads(threads) reduction(min : first) schedule(static)
    for (std::int64_t r = 0; r < rows; ++r)
        if (bad(r)) first = std::min(first, r);
    return first;
}

}  // namespace

void validate_mesh_arrays(const MeshView& mesh) {
    if (mesh.vertices == nullptr && mesh.num_vertices > 0)
        throw std::invalid_argument("vertices: null pointer for " + std::to_string(mesh.num_vertices) + " vertices");
    if (mesh.faces == nullptr && mesh.num_faces > 0)
        throw std::invalid_argument("faces: null pointer for " + std::to_string(mesh.num_faces) + " triangles");
    if (mesh.num_faces > kMaxTriangles)
        throw std::invalid_argument("faces: " + std::to_string(mesh.num_faces) +
                                    " triangles exceed the supported maximum of " + std::to_string(kMaxTriangles));
}

void validate_mesh(const MeshView& mesh, int threads) {
    validate_mesh_arrays(mesh);
    threads = cpu::resolve_threads(threads);
    const std::int64_t nv = static_cast<std::int64_t>(mesh.num_vertices);
    const std::int64_t bad_vertex = first_bad_row(nv, threads, [&](std::int64_t r) {
        const float* p = mesh.vertices + 3 * r;
        return !(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]));
    });
    if (bad_vertex < nv) {
        const float* p = mesh.vertices + 3 * bad_vertex;
        throw std::invalid_argument("vertices: row " + std::to_string(bad_vertex) + " is not finite (" +
                                    std::to_string(p[0]) + ", " + std::to_string(p[1]) + ", " +
                                    std::to_string(p[2]) + ")");
    }
    const std::int64_t nf = static_cast<std::int64_t>(mesh.num_faces);
    const std::uint64_t limit = mesh.num_vertices;
    const std::int64_t bad_face = first_bad_row(nf, threads, [&](std::int64_t r) {
        const std::uint32_t* f = mesh.faces + 3 * r;
        return f[0] >= limit || f[1] >= limit || f[2] >= limit;
    });
    if (bad_face < nf) {
        const std::uint32_t* f = mesh.faces + 3 * bad_face;
        int col = f[0] >= limit ? 0 : (f[1] >= limit ? 1 : 2);
        std::string value = mesh.signed_faces ? std::to_string(static_cast<std::int32_t>(f[col]))
                                              : std::to_string(f[col]);
        bool negative = mesh.signed_faces && static_cast<std::int32_t>(f[col]) < 0;
        throw std::invalid_argument("faces: row " + std::to_string(bad_face) + " has " +
                                    (negative ? "negative index " : "index ") + value +
                                    (negative ? "" : " out of range for " + std::to_string(mesh.num_vertices) +
                                                         " vertices"));
    }
}

}  // namespace trbvh
