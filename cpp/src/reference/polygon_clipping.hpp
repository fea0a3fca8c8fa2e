// Clipping of a triangle to axis-aligned planes, for SBVH's spatial splits (Stich et al. 2009): a
// reference split by a plane is bounded by the part of its triangle on each side, not by halves of its
// box, so that both children's boxes stay as tight as the geometry allows.
//
// A reference stands for the part of its triangle inside its box. Clipping the triangle to that box
// gives a convex polygon; each plane cut (Sutherland–Hodgman against one half-space) keeps it convex
// and adds at most one vertex, so 3 + 6 box planes + a few cuts fit in kMaxVertices.
//
// The references' pieces must cover the triangle: a ray that hits it must meet the box of some piece.
// Clipping runs in double precision and every box is rounded outwards to float. In float, a triangle
// nearly parallel to a plane (a floor a few ulps thick) is cut far from where it should be once
// earlier cuts have rounded its corners' coordinates, and parts of it fall out of every piece.
#pragma once

#include <cmath>

#include "reference/object_split_sweep.hpp"
#include "trbvh/core/aabb.hpp"

namespace trbvh::cpu {

inline void set_axis(Vec3& v, int axis, float value) { (axis == 0 ? v.x : (axis == 1 ? v.y : v.z)) = value; }

struct Point3d {
    double x, y, z;
};

inline double coord(const Point3d& p, int axis) { return axis == 0 ? p.x : (axis == 1 ? p.y : p.z); }

struct ConvexPolygon {
    static constexpr int kMaxVertices = 16;
    Point3d v[kMaxVertices];
    int n = 0;
};

/// The point of segment p-q on the plane x[axis] = pos, with that coordinate set exactly.
inline Point3d plane_crossing(const Point3d& p, const Point3d& q, int axis, double pos) {
    const double pa = coord(p, axis), qa = coord(q, axis);
    const double t = (pos - pa) / (qa - pa);
    Point3d x{p.x + (q.x - p.x) * t, p.y + (q.y - p.y) * t, p.z + (q.z - p.z) * t};
    (axis == 0 ? x.x : (axis == 1 ? x.y : x.z)) = pos;
    return x;
}

/// Cuts `poly` by the plane x[axis] = pos into the parts below (x <= pos) and above (x >= pos).
/// Vertices on the plane go to both parts.
inline void split_polygon(const ConvexPolygon& poly, int axis, double pos, ConvexPolygon& below,
                          ConvexPolygon& above) {
    below.n = above.n = 0;
    for (int i = 0; i < poly.n; ++i) {
        const Point3d& p = poly.v[i];
        const Point3d& q = poly.v[i + 1 == poly.n ? 0 : i + 1];
        const double pa = coord(p, axis), qa = coord(q, axis);
        if (pa <= pos) below.v[below.n++] = p;
        if (pa >= pos) above.v[above.n++] = p;
        if ((pa < pos && qa > pos) || (pa > pos && qa < pos)) {
            const Point3d x = plane_crossing(p, q, axis, pos);
            below.v[below.n++] = x;
            above.v[above.n++] = x;
        }
    }
}

/// The part of `poly` on one side of x[axis] = pos: below (x <= pos) or above (x >= pos).
inline ConvexPolygon clip_polygon(const ConvexPolygon& poly, int axis, double pos, bool keep_below) {
    ConvexPolygon below, above;
    split_polygon(poly, axis, pos, below, above);
    return keep_below ? below : above;
}

/// The triangle a, b, c clipped to `box` (empty when they do not meet).
inline ConvexPolygon triangle_in_box(const Vec3& a, const Vec3& b, const Vec3& c, const Aabb& box) {
    ConvexPolygon poly;
    poly.v[0] = {a.x, a.y, a.z}, poly.v[1] = {b.x, b.y, b.z}, poly.v[2] = {c.x, c.y, c.z};
    poly.n = 3;
    const Aabb whole = triangle_box(a, b, c);
    for (int axis = 0; axis < 3 && poly.n > 0; ++axis) {
        if (axis_of(whole.lo, axis) < axis_of(box.lo, axis))
            poly = clip_polygon(poly, axis, axis_of(box.lo, axis), false);
        if (poly.n > 0 && axis_of(whole.hi, axis) > axis_of(box.hi, axis))
            poly = clip_polygon(poly, axis, axis_of(box.hi, axis), true);
    }
    return poly;
}

/// A box in double precision, for the bounds of clipped polygons.
struct BoundsD {
    Point3d lo, hi;

    static BoundsD empty() { return {{HUGE_VAL, HUGE_VAL, HUGE_VAL}, {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL}}; }

    void grow(const Point3d& p) {
        lo = {p.x < lo.x ? p.x : lo.x, p.y < lo.y ? p.y : lo.y, p.z < lo.z ? p.z : lo.z};
        hi = {p.x > hi.x ? p.x : hi.x, p.y > hi.y ? p.y : hi.y, p.z > hi.z ? p.z : hi.z};
    }

    /// Rounded outwards to float and cut to `box` (a reference's box bounds its pieces); empty when
    /// nothing is left.
    Aabb outward_within(const Aabb& box) const {
        if (lo.x > hi.x) return Aabb::empty();
        return cut({float_below(lo.x), float_below(lo.y), float_below(lo.z)},
                   {float_above(hi.x), float_above(hi.y), float_above(hi.z)}, box);
    }

    /// Rounded to the nearest floats and cut to `box`: enough for an estimate.
    Aabb nearest_within(const Aabb& box) const {
        if (lo.x > hi.x) return Aabb::empty();
        return cut({static_cast<float>(lo.x), static_cast<float>(lo.y), static_cast<float>(lo.z)},
                   {static_cast<float>(hi.x), static_cast<float>(hi.y), static_cast<float>(hi.z)}, box);
    }

private:
    static Aabb cut(const Vec3& l, const Vec3& h, const Aabb& box) {
        const Aabb b{vmax(l, box.lo), vmin(h, box.hi)};
        return b.is_empty() ? Aabb::empty() : b;
    }

    /// The largest float <= d, and the smallest float >= d (d finite, within float range).
    static float float_below(double d) {
        const float f = static_cast<float>(d);
        return static_cast<double>(f) > d ? std::nextafter(f, -HUGE_VALF) : f;
    }
    static float float_above(double d) {
        const float f = static_cast<float>(d);
        return static_cast<double>(f) < d ? std::nextafter(f, HUGE_VALF) : f;
    }
};

/// The box of `poly`, rounded outwards and cut to `box`.
inline Aabb polygon_bounds_within(const ConvexPolygon& poly, const Aabb& box) {
    BoundsD b = BoundsD::empty();
    for (int i = 0; i < poly.n; ++i) b.grow(poly.v[i]);
    return b.outward_within(box);
}

}  // namespace trbvh::cpu
