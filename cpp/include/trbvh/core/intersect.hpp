// The two tests every ray query is made of: the ray/box slab test and the watertight ray/triangle test
// of Woop, Benthin & Wald, "Watertight Ray/Triangle Intersection", JCGT 2(1), 2013.
//
// Written once for host and device (TRBVH_HD, no std:: containers or exceptions). Both backends build
// it without FMA contraction, which the watertight test relies on: an edge shared by two triangles must
// give the two of them edge functions of exactly opposite sign, so that no ray slips between them.
#pragma once

#include <cfloat>
#include <cstdint>

#include "trbvh/core/aabb.hpp"

namespace trbvh {

/// The corners of one triangle in the mesh's winding order: corner[j][axis]. Plain arrays, so that the
/// test can read the axes in the order of each ray's permutation.
struct Triangle {
    float corner[3][3];
};

/// A ray origin + t·dir for t in [tmin, tmax]; t is measured in units of |dir| (dir need not be unit).
struct Ray {
    Vec3 origin, dir;
    float tmin, tmax;
};

/// A ray prepared for traversal: the inverse direction and its signs for the slab test, and the
/// permutation and shear of Woop et al. §3 that map the ray onto the +z axis of ray space.
struct TraceRay {
    Vec3 origin;
    Vec3 inv_dir;
    Vec3 inv_dir_far;       ///< inv_dir · kSlabFarScale, for the planes where the ray leaves a box
    int enter_hi[3];        ///< 1 where the ray enters a box through the hi plane of the axis (dir < 0)
    int kx, ky, kz;         ///< kz: the axis of the largest |dir| component; kx, ky keep the winding
    float ox, oy, oz;       ///< the origin permuted: origin[kx], origin[ky], origin[kz]
    float dx, dy, dz;       ///< the direction permuted likewise
    float sx, sy;           ///< shear constants: dir[kx]/dir[kz], dir[ky]/dir[kz]
    float tmin, tmax;
};

TRBVH_HD bool is_finite(float x) { return x - x == 0.0f; }

TRBVH_HD float axis(const Vec3& p, int k) { return k == 0 ? p.x : (k == 1 ? p.y : p.z); }

TRBVH_HD float abs_hd(float x) { return x < 0.0f ? -x : x; }

/// The padding of the far slab distances that makes the slab test conservative (Ize, "Robust BVH Ray
/// Traversal", JCGT 2(2), 2013): a near distance (plane − origin)·(1/dir) is rounded three times, a far one
/// (plane − origin)·((1/dir)·s) four times, so with ε = 2^-24 a box the ray touches is never culled when
/// s·(1 − ε)^4 ≥ (1 + ε)^3, i.e. s ≥ 1 + 7ε + O(ε²). s = 1 + 10ε, the float above 1 + 2·γ(4).
constexpr float kSlabFarScale = 1.0f + 5.0f * FLT_EPSILON;

/// Prepares `ray` for traversal. Returns false, and the ray misses everything, when a component is NaN
/// or infinite, the direction is zero, or the interval [tmin, tmax] is empty or NaN.
TRBVH_HD bool prepare_ray(const Ray& ray, TraceRay& out) {
    const Vec3 o = ray.origin, d = ray.dir;
    if (!(is_finite(o.x) && is_finite(o.y) && is_finite(o.z) && is_finite(d.x) && is_finite(d.y) &&
          is_finite(d.z)))
        return false;
    if (d.x == 0.0f && d.y == 0.0f && d.z == 0.0f) return false;
    if (!(ray.tmin <= ray.tmax)) return false;

    out.origin = o;
    out.inv_dir = {1.0f / d.x, 1.0f / d.y, 1.0f / d.z};
    out.inv_dir_far = {out.inv_dir.x * kSlabFarScale, out.inv_dir.y * kSlabFarScale, out.inv_dir.z * kSlabFarScale};
    out.enter_hi[0] = out.inv_dir.x < 0.0f;
    out.enter_hi[1] = out.inv_dir.y < 0.0f;
    out.enter_hi[2] = out.inv_dir.z < 0.0f;

    // Woop et al. §3: kz is the dominant axis; swapping kx and ky when dir[kz] < 0 keeps the winding,
    // so the sign of the edge functions says on which side of each edge the ray passes.
    const float ax = abs_hd(d.x), ay = abs_hd(d.y), az = abs_hd(d.z);
    const int kz = ax >= ay ? (ax >= az ? 0 : 2) : (ay >= az ? 1 : 2);
    int kx = kz + 1 == 3 ? 0 : kz + 1;
    int ky = kx + 1 == 3 ? 0 : kx + 1;
    if (axis(d, kz) < 0.0f) {
        const int swap = kx;
        kx = ky;
        ky = swap;
    }
    out.kx = kx;
    out.ky = ky;
    out.kz = kz;
    out.ox = axis(o, kx);
    out.oy = axis(o, ky);
    out.oz = axis(o, kz);
    out.dx = axis(d, kx);
    out.dy = axis(d, ky);
    out.dz = axis(d, kz);
    out.sx = axis(d, kx) / axis(d, kz);
    out.sy = axis(d, ky) / axis(d, kz);
    out.tmin = ray.tmin;
    out.tmax = ray.tmax;
    return true;
}


/// The slab test of one box, given by the planes the ray enters through (ex, ey, ez) and leaves through
/// (lx, ly, lz) on each axis: whether the ray meets it within [tmin, tmax]; `tnear` is where it enters.
/// A NaN slab distance (a plane through the origin of a ray parallel to it) constrains nothing: NaN is
/// always the first operand of the comparisons below, which then keep the running bound.
TRBVH_HD bool slab_test(float ex, float ey, float ez, float lx, float ly, float lz, const TraceRay& r, float tmax,
                        float& tnear) {
    const float nx = (ex - r.origin.x) * r.inv_dir.x;
    const float ny = (ey - r.origin.y) * r.inv_dir.y;
    const float nz = (ez - r.origin.z) * r.inv_dir.z;
    const float fx = (lx - r.origin.x) * r.inv_dir_far.x;
    const float fy = (ly - r.origin.y) * r.inv_dir_far.y;
    const float fz = (lz - r.origin.z) * r.inv_dir_far.z;
    const float enter = fmax_hd(nx, fmax_hd(ny, fmax_hd(nz, r.tmin)));
    const float leave = fmin_hd(fx, fmin_hd(fy, fmin_hd(fz, tmax)));
    tnear = enter;
    return enter <= leave;
}

/// The distance along the ray to the plane of corners p, q, w (given relative to the ray's origin in its axis
/// order), n·p / n·dir with n = (q − p) × (w − p), in double precision: n·p grows as the cube of the corners'
/// distance: it leaves float32's range from about 7e12 on and reaches its denormals within about 1e-13, where
/// double holds it for every float32 input.
TRBVH_HD double plane_distance_double(double px, double py, double pz, double qx, double qy, double qz, double wx,
                                      double wy, double wz, const TraceRay& r) {
    const double e1x = qx - px, e1y = qy - py, e1z = qz - pz;
    const double e2x = wx - px, e2y = wy - py, e2z = wz - pz;
    const double nx = e1y * e2z - e1z * e2y, ny = e1z * e2x - e1x * e2z, nz = e1x * e2y - e1y * e2x;
    const double along = (nx * r.dx + ny * r.dy) + nz * r.dz;
    return ((nx * px + ny * py) + nz * pz) / along;
}

/// intersect_triangle() where its float32 edge functions are not finite (corners beyond ~1e19 from the ray's
/// origin) and the signs of the finite ones do not rule a hit out: the same test in double precision, where
/// they stay finite. Two triangles that both come here still get exactly opposite edge functions on an edge
/// they share (the same products, subtracted in the opposite order).
TRBVH_HD bool intersect_triangle_double(const Triangle& tri, const TraceRay& r, float tmax, float& t, float& u,
                                        float& v) {
    double c[3][3];
    for (int j = 0; j < 3; ++j) {
        c[j][0] = static_cast<double>(tri.corner[j][r.kx]) - r.ox;
        c[j][1] = static_cast<double>(tri.corner[j][r.ky]) - r.oy;
        c[j][2] = static_cast<double>(tri.corner[j][r.kz]) - r.oz;
    }
    const double ax = c[0][0] - r.sx * c[0][2], ay = c[0][1] - r.sy * c[0][2];
    const double bx = c[1][0] - r.sx * c[1][2], by = c[1][1] - r.sy * c[1][2];
    const double cx = c[2][0] - r.sx * c[2][2], cy = c[2][1] - r.sy * c[2][2];
    const double eu = cx * by - cy * bx, ev = ax * cy - ay * cx, ew = bx * ay - by * ax;
    if ((eu < 0.0 || ev < 0.0 || ew < 0.0) && (eu > 0.0 || ev > 0.0 || ew > 0.0)) return false;
    const double det = eu + ev + ew;
    if (det == 0.0) return false;
    const double hit_t = plane_distance_double(c[0][0], c[0][1], c[0][2], c[1][0], c[1][1], c[1][2], c[2][0],
                                               c[2][1], c[2][2], r);
    if (!(hit_t >= r.tmin && hit_t <= tmax) || !is_finite(static_cast<float>(hit_t))) return false;
    t = static_cast<float>(hit_t);
    u = static_cast<float>(ev / det);
    v = static_cast<float>(ew / det);
    return true;
}

/// The watertight ray/triangle test (Woop et al. §3, Fig. 2). On a hit within [r.tmin, tmax] sets t and
/// the barycentrics u, v of corners 1 and 2 (the hit point is (1 − u − v)·c0 + u·c1 + v·c2) and returns true.
/// Both faces are hit. A triangle of zero area in ray space (det = 0) is never hit; the trace copy also
/// collapses triangles of zero area in 3-D to a point, so that no rounding can make one hit.
TRBVH_HD bool intersect_triangle(const Triangle& tri, const TraceRay& r, float tmax, float& t, float& u, float& v) {
    // Corners relative to the origin in the ray's axis order, then sheared so that the ray is the +z axis.
    const float* p = tri.corner[0];
    const float* q = tri.corner[1];
    const float* w = tri.corner[2];
    const float px = p[r.kx] - r.ox, py = p[r.ky] - r.oy, az = p[r.kz] - r.oz;
    const float qx = q[r.kx] - r.ox, qy = q[r.ky] - r.oy, bz = q[r.kz] - r.oz;
    const float wx = w[r.kx] - r.ox, wy = w[r.ky] - r.oy, cz = w[r.kz] - r.oz;
    const float ax = px - r.sx * az, ay = py - r.sy * az;
    const float bx = qx - r.sx * bz, by = qy - r.sy * bz;
    const float cx = wx - r.sx * cz, cy = wy - r.sy * cz;

    // Scaled barycentrics: the 2-D edge functions of the projected triangle at the origin.
    float eu = cx * by - cy * bx;
    float ev = ax * cy - ay * cx;
    float ew = bx * ay - by * ax;
    // An edge function of exactly 0 may be a rounded product difference: redo the three in double
    // precision, where a product of two floats is exact (Woop et al. §3.4).
    if (eu == 0.0f || ev == 0.0f || ew == 0.0f) {
        eu = static_cast<float>(static_cast<double>(cx) * by - static_cast<double>(cy) * bx);
        ev = static_cast<float>(static_cast<double>(ax) * cy - static_cast<double>(ay) * cx);
        ew = static_cast<float>(static_cast<double>(bx) * ay - static_cast<double>(by) * ax);
    }
    if ((eu < 0.0f || ev < 0.0f || ew < 0.0f) && (eu > 0.0f || ev > 0.0f || ew > 0.0f)) return false;
    const float det = eu + ev + ew;
    if (det == 0.0f) return false;
    // An edge function or their sum past float32's range (corners beyond ~1e19 from the origin): an infinity
    // keeps its sign, so the misses above stand, but a NaN (∞ − ∞) passed as a zero; decide in double.
    if (!is_finite(det)) return intersect_triangle_double(tri, r, tmax, t, u, v);

    // Hit distance from the triangle's plane, n·(c0 − o) / n·dir. Woop et al. interpolate the corners'
    // distances with the edge functions instead, which loses most digits on long slivers (the edge
    // functions cancel); which triangles are hit is decided above and does not depend on this.
    const float e1x = qx - px, e1y = qy - py, e1z = bz - az;
    const float e2x = wx - px, e2y = wy - py, e2z = cz - az;
    const float nx = e1y * e2z - e1z * e2y, ny = e1z * e2x - e1x * e2z, nz = e1x * e2y - e1y * e2x;
    const float along = (nx * r.dx + ny * r.dy) + nz * r.dz;
    const float to_plane = (nx * px + ny * py) + nz * az;
    float hit_t = to_plane / along;
    // n·p or n·dir past float32's range (corners beyond ~7e12 from the origin), or among its denormals, where
    // digits are lost (within ~1e-13): the same distance in double.
    if (!(abs_hd(to_plane) >= FLT_MIN && abs_hd(along) >= FLT_MIN && is_finite(hit_t)))
        hit_t = static_cast<float>(plane_distance_double(px, py, az, qx, qy, bz, wx, wy, cz, r));
    if (!(hit_t >= r.tmin && hit_t <= tmax) || !is_finite(hit_t)) return false;
    const float inv_det = 1.0f / det;
    t = hit_t;
    u = ev * inv_det;
    v = ew * inv_det;
    return true;
}

}  // namespace trbvh
