#include "cpu/triangle_references.hpp"

#include <vector>

#include "cpu/parallel.hpp"

namespace trbvh::cpu {

References triangle_references(const MeshView& mesh, int threads) {
    References refs;
    const std::int64_t m = static_cast<std::int64_t>(mesh.num_faces);
    refs.box.resize(static_cast<std::size_t>(m));
    refs.prim.resize(static_cast<std::size_t>(m));
    // The doubled centroids' bounds on the way (the LBVH's Morton grid), one box per thread; min and max are
    // exact, so the order of uniting them changes nothing.
    std::vector<Aabb> partial(static_cast<std::size_t>(threads), Aabb::empty());
#pragma omp parallel num_threads(threads)
    {
        Aabb local = Aabb::empty();
#pragma omp for schedule(static) nowait
        for (std::int64_t f = 0; f < m; ++f) {
            const Aabb b = triangle_box(mesh.vertex(mesh.index(f, 0)), mesh.vertex(mesh.index(f, 1)),
                                        mesh.vertex(mesh.index(f, 2)));
            refs.box[f] = b;
            refs.prim[f] = static_cast<std::int32_t>(f);
            local.grow(b.centroid2());
        }
#ifdef _OPENMP
        partial[static_cast<std::size_t>(omp_get_thread_num())] = local;
#else
        partial[0] = local;
#endif
    }
    for (const Aabb& b : partial) refs.morton_bounds.grow(b);
    return refs;
}

}  // namespace trbvh::cpu
