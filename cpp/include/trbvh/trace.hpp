// Ray queries on a built BVH: closest hit and any hit, on the CPU (OpenMP over rays).
#pragma once

#include <cstddef>
#include <cstdint>

#include "trbvh/bvh.hpp"

namespace trbvh {

/// Non-owning views of a batch of rays: ray i starts at origins + i·origin_stride and points along
/// directions + i·direction_stride (3 floats each; a stride of 6 reads one (N, 6) array of
/// origin|direction rows). tmin/tmax are per ray with stride 1, or one value for all with stride 0; a null
/// tmin means 0 and a null tmax +inf for every ray.
struct RaysView {
    const float* origins = nullptr;     ///< may be null only if count = 0
    const float* directions = nullptr;  ///< need not be normalized: t is in units of |direction|
    std::size_t origin_stride = 3, direction_stride = 3;  ///< floats from one ray's start to the next's
    std::size_t count = 0;              ///< N, the number of rays
    const float* tmin = nullptr;        ///< null: 0 for every ray
    const float* tmax = nullptr;        ///< null: +inf for every ray
    std::size_t tmin_stride = 0, tmax_stride = 0;  ///< 1 for one value per ray, 0 for one value for all
};

/// Output arrays of `count` entries each. A miss gives t = +inf, prim = -1, u = v = 0.
struct HitsView {
    float* t = nullptr;
    std::int32_t* prim = nullptr;  ///< the triangle's index in the mesh
    float* u = nullptr;            ///< barycentrics: the hit point is (1 − u − v)·v0 + u·v1 + v·v2
    float* v = nullptr;
    /// Optional: the traversal steps of each ray (nodes visited, leaves included; 0 for a ray not traced).
    /// nullptr, the default, counts nothing and runs the uncounted traversal.
    std::int32_t* steps = nullptr;
};

/// Closest hit of each ray within [tmin, tmax] (watertight test of Woop et al. 2013). Rays with a NaN or
/// infinite component, a zero direction or an empty interval miss, at about the cost of a bounds check
/// (bench/bench_robustness.py). `threads` 0 = all available. Reads only `bvh` (its trace copy), never the
/// mesh it was built from; several threads may trace one Bvh at once.
/// Throws std::invalid_argument when origins, directions or an output array is null for a nonzero count,
/// or threads < 0.
void intersect(const Bvh& bvh, const RaysView& rays, const HitsView& hits, int threads);

/// Whether each ray hits anything within [tmin, tmax] (1) or not (0); stops at the first hit found.
/// Throws std::invalid_argument as intersect() does.
void occluded(const Bvh& bvh, const RaysView& rays, std::uint8_t* out, int threads);

}  // namespace trbvh
