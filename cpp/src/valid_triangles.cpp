// The compaction of the valid triangles: flag each triangle, count the valid ones per fixed-size block,
// prefix-sum the block counts, scatter. The blocks do not depend on the thread count, so neither does
// the output order: the input order.
#include "trbvh/valid_triangles.hpp"

#include <algorithm>

#include "cpu/parallel.hpp"
#include "trbvh/core/valid_triangle.hpp"

namespace trbvh {

namespace {

constexpr std::int64_t kBlock = 1 << 14;

}  // namespace

MeshView ValidTriangles::mesh() const {
    if (num_skipped == 0) return input;
    MeshView out = input;
    out.faces = faces.data();
    out.num_faces = original.size();
    out.signed_faces = false;  // every remaining index is in range, so its sign no longer matters
    return out;
}

ValidTriangles valid_triangles(const MeshView& mesh, int threads) {
    validate_mesh_arrays(mesh);
    threads = cpu::resolve_threads(threads);
    ValidTriangles out;
    out.input = mesh;
    const std::int64_t m = static_cast<std::int64_t>(mesh.num_faces);
    const std::int64_t num_blocks = (m + kBlock - 1) / kBlock;
    std::vector<std::uint8_t> valid(static_cast<std::size_t>(m));
    std::vector<std::int64_t> block_offset(static_cast<std::size_t>(num_blocks) + 1, 0);
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::int64_t b = 0; b < num_blocks; ++b) {
        std::int64_t count = 0;
        for (std::int64_t f = b * kBlock; f < std::min(m, (b + 1) * kBlock); ++f) {
            valid[f] = triangle_is_valid(mesh.vertices, mesh.num_vertices, mesh.faces + 3 * f, mesh.signed_faces);
            count += valid[f];
        }
        block_offset[b + 1] = count;
    }
    for (std::int64_t b = 0; b < num_blocks; ++b) block_offset[b + 1] += block_offset[b];
    const std::int64_t num_valid = block_offset[num_blocks];
    out.num_skipped = static_cast<std::size_t>(m - num_valid);
    if (out.num_skipped == 0) return out;

    out.faces.resize(3 * static_cast<std::size_t>(num_valid));
    out.original.resize(static_cast<std::size_t>(num_valid));
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::int64_t b = 0; b < num_blocks; ++b) {
        std::int64_t k = block_offset[b];
        for (std::int64_t f = b * kBlock; f < std::min(m, (b + 1) * kBlock); ++f) {
            if (!valid[f]) continue;
            std::copy(mesh.faces + 3 * f, mesh.faces + 3 * f + 3, out.faces.begin() + 3 * k);
            out.original[k++] = static_cast<std::int32_t>(f);
        }
    }
    return out;
}

}  // namespace trbvh
