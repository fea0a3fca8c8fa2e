#include "cpu/morton_codes.hpp"

#include <algorithm>

#include "cpu/parallel.hpp"
#include "trbvh/core/morton.hpp"

namespace trbvh::cpu {

Aabb centroid_bounds(const References& refs, int threads) {
    const std::int64_t m = static_cast<std::int64_t>(refs.size());
    std::vector<Aabb> partial(static_cast<std::size_t>(threads), Aabb::empty());
#pragma omp parallel num_threads(threads)
    {
        Aabb local = Aabb::empty();
#pragma omp for schedule(static) nowait
        for (std::int64_t i = 0; i < m; ++i) local.grow(refs.box[i].centroid2());
#ifdef _OPENMP
        partial[static_cast<std::size_t>(omp_get_thread_num())] = local;
#else
        partial[0] = local;
#endif
    }
    Aabb bounds = Aabb::empty();
    for (const Aabb& b : partial) bounds.grow(b);
    return bounds;
}

Aabb morton_grid_bounds(const References& refs, int threads) {
    return refs.morton_bounds.is_empty() ? centroid_bounds(refs, threads) : refs.morton_bounds;
}

NoInitVector<std::uint64_t> morton_codes(const References& refs, const Aabb& bounds, NoInitVector<std::int32_t>& order,
                                         int threads) {
    const std::int64_t m = static_cast<std::int64_t>(refs.size());
    NoInitVector<std::uint64_t> codes(static_cast<std::size_t>(m));
    order.resize(static_cast<std::size_t>(m));
    const MortonGrid grid = morton_grid(bounds);
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::int64_t i = 0; i < m; ++i) {
        codes[i] = morton_code(grid, refs.box[i].centroid2());
        order[i] = static_cast<std::int32_t>(i);
    }
    return codes;
}

}  // namespace trbvh::cpu
