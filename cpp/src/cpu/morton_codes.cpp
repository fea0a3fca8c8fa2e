#include "cpu/morton_codes.hpp"

#include <algorithm>

#include "cpu/parallel.hpp"
#include "trbvh/core/morton.hpp"

#if defined(__x86_64__) && (defined(__GNUC__) || defined(__clang__))
#include <immintrin.h>
#define TRBVH_MORTON_PDEP 1
#endif

namespace trbvh::cpu {

namespace {

/// Fills codes[i] with the code of point_of(i), and order[i] = i where `order` is given, for i < m.
template <class PointOf>
void fill_codes(const MortonGrid& grid, std::int64_t m, PointOf point_of, std::uint64_t* codes, std::int32_t* order,
                int threads) {
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::int64_t i = 0; i < m; ++i) {
        codes[i] = morton_code(grid, point_of(i));
        if (order != nullptr) order[i] = static_cast<std::int32_t>(i);
    }
}

#ifdef TRBVH_MORTON_PDEP
/// morton_code with BMI2's bit deposit: one instruction spreads an axis' 20 bits to every third bit, in place
/// of morton_spread's five shift-and-mask steps. Same codes.
__attribute__((target("bmi2"))) inline std::uint64_t pdep_code(const MortonGrid& g, Vec3 p) {
    return _pdep_u64(morton_quantize(p.x, g.lo.x, g.scale.x), 0x4924924924924924ull) |
           _pdep_u64(morton_quantize(p.y, g.lo.y, g.scale.y), 0x2492492492492492ull) |
           _pdep_u64(morton_quantize(p.z, g.lo.z, g.scale.z), 0x1249249249249249ull);
}

/// fill_codes with pdep_code; the loop is its own, so that OpenMP's outlined body has BMI2 too.
template <class PointOf>
__attribute__((target("bmi2"))) void fill_codes_pdep(const MortonGrid& grid, std::int64_t m, PointOf point_of,
                                                     std::uint64_t* codes, std::int32_t* order, int threads) {
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::int64_t i = 0; i < m; ++i) {
        codes[i] = pdep_code(grid, point_of(i));
        if (order != nullptr) order[i] = static_cast<std::int32_t>(i);
    }
}

/// Whether the bit deposit is fast here: BMI2 present, and not the AMD cores (Zen 1 and 2) that run it in
/// microcode at tens of cycles.
bool pdep_is_fast() {
    static const bool fast = [] {
        __builtin_cpu_init();
        return __builtin_cpu_supports("bmi2") && !__builtin_cpu_is("znver1") && !__builtin_cpu_is("znver2");
    }();
    return fast;
}
#endif

template <class PointOf>
void dispatch_codes(const MortonGrid& grid, std::int64_t m, PointOf point_of, std::uint64_t* codes,
                    std::int32_t* order, int threads, MortonMethod method) {
#ifdef TRBVH_MORTON_PDEP
    if (method == MortonMethod::Fastest && pdep_is_fast()) {
        fill_codes_pdep(grid, m, point_of, codes, order, threads);
        return;
    }
#else
    (void)method;
#endif
    fill_codes(grid, m, point_of, codes, order, threads);
}

}  // namespace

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
    const Aabb* box = refs.box.data();
    dispatch_codes(
        morton_grid(bounds), m, [box](std::int64_t i) { return box[i].centroid2(); }, codes.data(), order.data(),
        threads, MortonMethod::Fastest);
    return codes;
}

void morton_codes_of_points(const float* points, std::int64_t n, const Aabb& bounds, std::uint64_t* codes,
                            MortonMethod method) {
    dispatch_codes(
        morton_grid(bounds), n,
        [points](std::int64_t i) { return Vec3{points[3 * i], points[3 * i + 1], points[3 * i + 2]}; }, codes,
        nullptr, 1, method);
}

bool morton_uses_pdep() {
#ifdef TRBVH_MORTON_PDEP
    return pdep_is_fast();
#else
    return false;
#endif
}

}  // namespace trbvh::cpu
