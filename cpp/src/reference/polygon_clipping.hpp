// Clipping of a triangle to axis-aligned planes, for SBVH's spatial splits (Stich et al. 2009): a
// reference split by a plane is bounded by the part of its triangle on each side, not by halves of its
// box, so that both children's boxes stay as tight as the geometry allows.
//
// A reference stands for the part of its triangle inside its box. Clipping the triangle to that box
// gives a convex polygon; each plane cut (Sutherland–Hodgman against one half-space) keeps it convex
// and adds at most one vertex, so 3 + 6 box planes + a few cuts fit in kMaxVertices.
#pragma once

#include "reference/object_split_sweep.hpp"
#include "trbvh/core/aabb.hpp"

namespace trbvh::cpu {

inline void set_axis(Vec3& v, int axis, float value) { (axis == 0 ? v.x : (axis == 1 ? v.y : v.z)) = value; }

struct ConvexPolygon {
    static constexpr int kMaxVertices = 16;
    Vec3 v[kMaxVertices];
    int n = 0;
};

/// The point of segment p-q on the plane x[axis] = pos, with that coordinate set exactly.
inline Vec3 plane_crossing(const Vec3& p, const Vec3& q, int axis, float pos) {
    const float pa = axis_of(p, axis), qa = axis_of(q, axis);
    const float t = (pos - pa) / (qa - pa);
    Vec3 x{p.x + (q.x - p.x) * t, p.y + (q.y - p.y) * t, p.z + (q.z - p.z) * t};
    set_axis(x, axis, pos);
    return x;
}

/// Cuts `poly` by the plane x[axis] = pos into the parts below (x <= pos) and above (x >= pos).
/// Vertices on the plane go to both parts.
inline void split_polygon(const ConvexPolygon& poly, int axis, float pos, ConvexPolygon& below,
                          ConvexPolygon& above) {
    below.n = above.n = 0;
    for (int i = 0; i < poly.n; ++i) {
        const Vec3& p = poly.v[i];
        const Vec3& q = poly.v[i + 1 == poly.n ? 0 : i + 1];
        const float pa = axis_of(p, axis), qa = axis_of(q, axis);
        if (pa <= pos) below.v[below.n++] = p;
        if (pa >= pos) above.v[above.n++] = p;
        if ((pa < pos && qa > pos) || (pa > pos && qa < pos)) {
            const Vec3 x = plane_crossing(p, q, axis, pos);
            below.v[below.n++] = x;
            above.v[above.n++] = x;
        }
    }
}

/// The part of `poly` on one side of x[axis] = pos: below (x <= pos) or above (x >= pos).
inline ConvexPolygon clip_polygon(const ConvexPolygon& poly, int axis, float pos, bool keep_below) {
    ConvexPolygon below, above;
    split_polygon(poly, axis, pos, below, above);
    return keep_below ? below : above;
}

/// The triangle a, b, c clipped to `box` (empty when they do not meet).
inline ConvexPolygon triangle_in_box(const Vec3& a, const Vec3& b, const Vec3& c, const Aabb& box) {
    ConvexPolygon poly;
    poly.v[0] = a, poly.v[1] = b, poly.v[2] = c;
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

/// The box of `poly` within `box`: clipping rounds, and the reference's box is a hard bound.
inline Aabb polygon_bounds_within(const ConvexPolygon& poly, const Aabb& box) {
    Aabb b = Aabb::empty();
    for (int i = 0; i < poly.n; ++i) b.grow(poly.v[i]);
    b = {vmax(b.lo, box.lo), vmin(b.hi, box.hi)};
    return b.is_empty() ? Aabb::empty() : b;
}

}  // namespace trbvh::cpu
