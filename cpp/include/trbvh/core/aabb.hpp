// Axis-aligned bounding boxes and their surface area, the quantity every cost in the paper is built on.
#pragma once

#include <cfloat>

#include "trbvh/core/hd.hpp"

namespace trbvh {

struct Vec3 {
    float x, y, z;
};

TRBVH_HD Vec3 vmin(Vec3 a, Vec3 b) { return {fmin_hd(a.x, b.x), fmin_hd(a.y, b.y), fmin_hd(a.z, b.z)}; }
TRBVH_HD Vec3 vmax(Vec3 a, Vec3 b) { return {fmax_hd(a.x, b.x), fmax_hd(a.y, b.y), fmax_hd(a.z, b.z)}; }

/// An axis-aligned box [lo, hi]. The empty box has lo = +FLT_MAX, hi = -FLT_MAX so that it is the
/// identity of `merge`.
struct Aabb {
    Vec3 lo, hi;

    TRBVH_HD static Aabb empty() { return {{FLT_MAX, FLT_MAX, FLT_MAX}, {-FLT_MAX, -FLT_MAX, -FLT_MAX}}; }
    TRBVH_HD static Aabb of_point(Vec3 p) { return {p, p}; }

    TRBVH_HD bool is_empty() const { return lo.x > hi.x || lo.y > hi.y || lo.z > hi.z; }
    TRBVH_HD void grow(Vec3 p) { lo = vmin(lo, p); hi = vmax(hi, p); }
    TRBVH_HD void grow(const Aabb& b) { lo = vmin(lo, b.lo); hi = vmax(hi, b.hi); }

    /// Twice the centroid; halving is left to the caller so that no rounding enters here.
    TRBVH_HD Vec3 centroid2() const { return {lo.x + hi.x, lo.y + hi.y, lo.z + hi.z}; }

    /// Half of the surface area: dx*dy + dy*dz + dz*dx. Every SAH quantity in trbvh is a ratio of
    /// areas or a sum of them, so the factor 2 is dropped everywhere. Evaluated in one fixed order,
    /// with no fused multiply-add, so host and device round identically. An empty box has area 0.
    TRBVH_HD float half_area() const {
        if (is_empty()) return 0.0f;
        float dx = hi.x - lo.x, dy = hi.y - lo.y, dz = hi.z - lo.z;
        float xy = dx * dy;
        float yz = dy * dz;
        float zx = dz * dx;
        return (xy + yz) + zx;
    }
};

TRBVH_HD Aabb merge(const Aabb& a, const Aabb& b) { return {vmin(a.lo, b.lo), vmax(a.hi, b.hi)}; }

TRBVH_HD Aabb triangle_box(Vec3 a, Vec3 b, Vec3 c) { return {vmin(vmin(a, b), c), vmax(vmax(a, b), c)}; }

/// Box *p of an array of boxes, read or written. On a GPU as three 8-byte words, not six 4-byte ones: an Aabb
/// has the alignment of a float, so the compiler moves it a float at a time, but every array of boxes on the
/// device starts 8-byte aligned (the pool allocates on 256-byte boundaries, and a tree's nodes begin one box
/// into theirs), so each box is. Half the instructions, and a warp's store of 32 consecutive boxes touches
/// each sector 3 times, not 6.
TRBVH_HD Aabb load_box(const Aabb* p) {
#if defined(__CUDA_ARCH__)
    const float2* w = reinterpret_cast<const float2*>(p);
    const float2 a = w[0], b = w[1], c = w[2];
    return {{a.x, a.y, b.x}, {b.y, c.x, c.y}};
#else
    return *p;
#endif
}

TRBVH_HD void store_box(Aabb* p, const Aabb& box) {
#if defined(__CUDA_ARCH__)
    float2* w = reinterpret_cast<float2*>(p);
    w[0] = make_float2(box.lo.x, box.lo.y);
    w[1] = make_float2(box.lo.z, box.hi.x);
    w[2] = make_float2(box.hi.y, box.hi.z);
#else
    *p = box;
#endif
}

}  // namespace trbvh
