#include "cpu/triangle_references.hpp"

namespace trbvh::cpu {

References triangle_references(const MeshView& mesh, int threads) {
    References refs;
    const std::int64_t m = static_cast<std::int64_t>(mesh.num_faces);
    refs.box.resize(static_cast<std::size_t>(m));
    refs.prim.resize(static_cast<std::size_t>(m));
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::int64_t f = 0; f < m; ++f) {
        refs.box[f] = triangle_box(mesh.vertex(mesh.index(f, 0)), mesh.vertex(mesh.index(f, 1)),
                                   mesh.vertex(mesh.index(f, 2)));
        refs.prim[f] = static_cast<std::int32_t>(f);
    }
    return refs;
}

}  // namespace trbvh::cpu
