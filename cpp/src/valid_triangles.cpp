// The compaction of the valid triangles: flag each triangle and count the valid ones by a chunked prefix
// sum, then scatter. The chunks do not depend on the thread count, so neither does the output order: the
// input order.
#include "trbvh/valid_triangles.hpp"

#include <algorithm>

#include "cpu/chunked_prefix_sum.hpp"
#include "cpu/parallel.hpp"
#include "trbvh/core/valid_triangle.hpp"

namespace trbvh {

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
    std::vector<std::uint8_t> valid(static_cast<std::size_t>(m));
    cpu::ChunkedPrefixSum valid_before(m, threads);
    const std::int64_t num_valid = valid_before.sum([&](std::int64_t f) {
        valid[f] = triangle_is_valid(mesh.vertices, mesh.num_vertices, mesh.faces + 3 * f, mesh.signed_faces);
        return valid[f];
    });
    out.num_skipped = static_cast<std::size_t>(m - num_valid);
    if (out.num_skipped == 0) return out;

    out.faces.resize(3 * static_cast<std::size_t>(num_valid));
    out.original.resize(static_cast<std::size_t>(num_valid));
    valid_before.each([&](std::int64_t f) { return valid[f]; },
                      [&](std::int64_t f, std::int64_t k) {
                          if (!valid[f]) return;
                          std::copy(mesh.faces + 3 * f, mesh.faces + 3 * f + 3, out.faces.begin() + 3 * k);
                          out.original[k] = static_cast<std::int32_t>(f);
                      });
    return out;
}

}  // namespace trbvh
