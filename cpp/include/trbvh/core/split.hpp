// Triangle pre-splitting (paper §5), the per-triangle and per-task math, written once for host and
// device: the priority of Eq. 5 and 6, the split count ⌊D·p_t⌋, the split plane of §5.2 and one split
// task of §5.1. The drivers (the CPU's cpu/presplit.cpp, a GPU's per-warp task pool) only schedule these.
//
// The grid. The planes a split should follow are the planes the LBVH hierarchy splits at (§5.2). The
// LBVH quantizes doubled centroids (lo + hi) on a MortonGrid spanned by the doubled centroids, so a
// reference goes to the left of the hierarchy's plane at cell boundary c of an axis exactly when its
// doubled centroid quantizes below c. A point p of space lies on the same side as a reference whose
// centroid is p, i.e. as the doubled point 2p: every function here therefore takes the LBVH's grid
// (over doubled centroids) and evaluates it at doubled points. The pre-split hands this grid on to the
// LBVH (References::morton_bounds) so that the split references are sorted on the very planes they were
// cut at; pieces whose centroid falls outside it are clamped into its boundary cells, which keeps their
// order along each axis.
//
// Numerics: no fused multiply-add (see hd.hpp), ties to the lowest axis, the cube root by a fixed Newton
// iteration rather than a library cbrtf, and clipping in double rounded outward to float, so that host
// and device give the same pieces and every piece's box holds its part of the triangle.
#pragma once

#include <cfloat>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "trbvh/core/aabb.hpp"
#include "trbvh/core/morton.hpp"

namespace trbvh {

namespace split_detail {

struct DVec3 {
    double v[3];
};

TRBVH_HD float axis_of(Vec3 p, int axis) { return axis == 0 ? p.x : (axis == 1 ? p.y : p.z); }
TRBVH_HD float abs_hd(float x) { return x < 0.0f ? -x : x; }
TRBVH_HD DVec3 to_double(Vec3 p) { return {{p.x, p.y, p.z}}; }

TRBVH_HD std::uint32_t float_bits(float f) {
#if defined(__CUDA_ARCH__)
    return __float_as_uint(f);
#else
    std::uint32_t u;
    std::memcpy(&u, &f, sizeof u);
    return u;
#endif
}

TRBVH_HD float bits_float(std::uint32_t u) {
#if defined(__CUDA_ARCH__)
    return __uint_as_float(u);
#else
    float f;
    std::memcpy(&f, &u, sizeof f);
    return f;
#endif
}

/// The next float towards −∞ (for finite f).
TRBVH_HD float next_down(float f) {
    if (f == 0.0f) return -FLT_TRUE_MIN;
    const std::uint32_t u = float_bits(f);
    return bits_float(f > 0.0f ? u - 1u : u + 1u);
}

/// The largest float <= d and the smallest float >= d: rounding a box outward keeps it conservative.
TRBVH_HD float round_down(double d) {
    const float f = static_cast<float>(d);
    return static_cast<double>(f) > d ? next_down(f) : f;
}
TRBVH_HD float round_up(double d) {
    const float f = static_cast<float>(d);
    return static_cast<double>(f) < d ? -next_down(-f) : f;
}

/// 2^k as a double, for −1022 <= k <= 1023.
TRBVH_HD double double_power_of_two(int k) {
#if defined(__CUDA_ARCH__)
    return __longlong_as_double(static_cast<long long>(k + 1023) << 52);
#else
    const std::uint64_t u = static_cast<std::uint64_t>(k + 1023) << 52;
    double d;
    std::memcpy(&d, &u, sizeof d);
    return d;
#endif
}

/// 2^k as a float, for −126 <= k <= 127.
TRBVH_HD float power_of_two(int k) { return bits_float(static_cast<std::uint32_t>(k + 127) << 23); }

/// The point of segment p→q where coordinate `axis` equals `value` (p and q on opposite sides of it),
/// with that coordinate set exactly.
TRBVH_HD DVec3 crossing(const DVec3& p, const DVec3& q, int axis, double value) {
    const double t = (value - p.v[axis]) / (q.v[axis] - p.v[axis]);
    DVec3 r;
    for (int k = 0; k < 3; ++k) r.v[k] = p.v[k] + t * (q.v[k] - p.v[k]);
    r.v[axis] = value;
    return r;
}

/// A convex polygon: a triangle clipped by the 6 planes of a box has at most 9 vertices; the room for 16
/// leaves a margin for vertices that rounding puts on the wrong side of a plane.
constexpr int kPolygonCapacity = 16;
struct Polygon {
    DVec3 v[kPolygonCapacity];
    int n;
};

/// Sutherland–Hodgman against one half-space: keeps the part with sign·(x_axis − value) >= 0. Each vertex is
/// read and classified once, and carried on as the start of the next edge. `in` and `out` are distinct.
TRBVH_HD void clip(const Polygon& __restrict__ in, int axis, double value, double sign, Polygon& __restrict__ out) {
    out.n = 0;
    if (in.n == 0) return;
    DVec3 p = in.v[0];
    bool p_in = sign * (p.v[axis] - value) >= 0.0;
    for (int i = 0; i < in.n; ++i) {
        const DVec3 q = in.v[i + 1 == in.n ? 0 : i + 1];
        const bool q_in = sign * (q.v[axis] - value) >= 0.0;
        if (p_in && out.n < kPolygonCapacity) out.v[out.n++] = p;
        if (p_in != q_in && out.n < kPolygonCapacity) out.v[out.n++] = crossing(p, q, axis, value);
        p = q;
        p_in = q_in;
    }
}

/// The triangle's part inside `box`, the region of a split task (see split_task), clipped only by the
/// planes that cut it; `scratch` is a second buffer. Returns the buffer that holds the result.
TRBVH_HD const Polygon& clip_to_box(Vec3 a, Vec3 b, Vec3 c, const Aabb& box, Polygon& poly, Polygon& scratch) {
    Polygon* cur = &poly;
    Polygon* next = &scratch;
    cur->n = 3;
    cur->v[0] = to_double(a);
    cur->v[1] = to_double(b);
    cur->v[2] = to_double(c);
    for (int axis = 0; axis < 3 && cur->n > 0; ++axis) {
        const double lo = axis_of(box.lo, axis), hi = axis_of(box.hi, axis);
        bool below = false, above = false;
        for (int i = 0; i < cur->n; ++i) {
            below = below || cur->v[i].v[axis] < lo;
            above = above || cur->v[i].v[axis] > hi;
        }
        if (below) {
            clip(*cur, axis, lo, 1.0, *next);
            Polygon* t = cur;
            cur = next;
            next = t;
        }
        if (above) {
            clip(*cur, axis, hi, -1.0, *next);
            Polygon* t = cur;
            cur = next;
            next = t;
        }
    }
    return *cur;
}

/// Bounds in double, grown point by point; empty (lo > hi) until the first point.
struct DBox {
    double lo[3], hi[3];

    TRBVH_HD static DBox empty() { return {{DBL_MAX, DBL_MAX, DBL_MAX}, {-DBL_MAX, -DBL_MAX, -DBL_MAX}}; }
    TRBVH_HD bool is_empty() const { return lo[0] > hi[0]; }
    TRBVH_HD void grow(const DVec3& p) {
        for (int k = 0; k < 3; ++k) {
            lo[k] = p.v[k] < lo[k] ? p.v[k] : lo[k];
            hi[k] = p.v[k] > hi[k] ? p.v[k] : hi[k];
        }
    }
};

/// A double box rounded outward to float and kept inside `bound` (which holds the same part of the
/// triangle, so the intersection still does).
TRBVH_HD Aabb outward_within(const DBox& d, const Aabb& bound) {
    Aabb r{{round_down(d.lo[0]), round_down(d.lo[1]), round_down(d.lo[2])},
           {round_up(d.hi[0]), round_up(d.hi[1]), round_up(d.hi[2])}};
    r.lo = vmax(r.lo, bound.lo);
    r.hi = vmin(r.hi, bound.hi);
    return r;
}

/// The two parts of a convex polygon on either side of x_axis = x (§5.1), bounded while its edges go by:
/// add(p, q) takes vertex p and the edge p→q, for each edge in the polygon's order.
struct SplitBounds {
    int axis;
    double x;
    DBox below = DBox::empty(), above = DBox::empty();

    TRBVH_HD void add(const DVec3& p, const DVec3& q) {
        if (p.v[axis] <= x) below.grow(p);
        if (p.v[axis] >= x) above.grow(p);
        if ((p.v[axis] < x && q.v[axis] > x) || (p.v[axis] > x && q.v[axis] < x)) {
            const DVec3 r = crossing(p, q, axis, x);
            below.grow(r);
            above.grow(r);
        }
    }
    /// The parts' boxes, rounded outward and kept inside `box`; false when a side holds none of the polygon.
    TRBVH_HD bool finish(const Aabb& box, Aabb& lo_box, Aabb& hi_box) const {
        if (below.is_empty() || above.is_empty()) return false;
        lo_box = outward_within(below, box);
        hi_box = outward_within(above, box);
        return !lo_box.is_empty() && !hi_box.is_empty();
    }
};

}  // namespace split_detail

struct SplitPlane {
    int axis;
    float position;
};

/// Eq. 5: A_ideal = ||d1 × d2||_1, the total surface area of infinitely many boxes tiling the triangle.
TRBVH_HD float ideal_area(Vec3 a, Vec3 b, Vec3 c) {
    const Vec3 d1{b.x - a.x, b.y - a.y, b.z - a.z};
    const Vec3 d2{c.x - a.x, c.y - a.y, c.z - a.z};
    const float cx = d1.y * d2.z - d1.z * d2.y;
    const float cy = d1.z * d2.x - d1.x * d2.z;
    const float cz = d1.x * d2.y - d1.y * d2.x;
    using split_detail::abs_hd;
    return (abs_hd(cx) + abs_hd(cy)) + abs_hd(cz);
}

/// §5.2: the most important spatial-median plane of the LBVH's grid that lies strictly inside `box`,
/// found from the highest bit in which the Morton codes of the box's corners differ (evaluated on the
/// grid over doubled centroids at the doubled corners; per axis, the highest differing bit of the two
/// corner cells, the x axis first among equal levels, as x takes bit 3k+2 of the code). A corner lying
/// exactly on that plane (the cut face of an earlier split) does not cross it: its cell is moved to the
/// plane's side and the search goes on. Returns the plane's Morton bit (3·level + 2 − axis), or -1 when the
/// box crosses none (it lies within one cell).
TRBVH_HD int median_plane(const MortonGrid& grid, const Aabb& box, SplitPlane& plane) {
    using split_detail::axis_of;
    std::uint32_t cell_lo[3], cell_hi[3];
    for (int a = 0; a < 3; ++a) {
        const float lo = axis_of(box.lo, a), hi = axis_of(box.hi, a);
        cell_lo[a] = morton_quantize(lo + lo, axis_of(grid.lo, a), axis_of(grid.scale, a));
        cell_hi[a] = morton_quantize(hi + hi, axis_of(grid.lo, a), axis_of(grid.scale, a));
    }
    for (int step = 0; step < 3 * kMortonBitsPerAxis; ++step) {
        int axis = -1, level = -1;
        for (int a = 0; a < 3; ++a) {
            if (cell_lo[a] == cell_hi[a]) continue;
            const int l = 31 - clz32(cell_lo[a] ^ cell_hi[a]);
            if (l > level) level = l, axis = a;
        }
        if (axis < 0) return -1;
        const std::uint32_t cell = (cell_hi[axis] >> level) << level;
        const float position = 0.5f * (axis_of(grid.lo, axis) + static_cast<float>(cell) / axis_of(grid.scale, axis));
        if (axis_of(box.lo, axis) < position && position < axis_of(box.hi, axis)) {
            plane = {axis, position};
            return 3 * level + 2 - axis;
        }
        if (position >= axis_of(box.hi, axis))
            cell_hi[axis] = cell - 1u;
        else
            cell_lo[axis] = cell;
    }
    return -1;
}

/// The importance i of §5.2 of the plane of Morton bit `bit`: the planes of its level are x = j·2^i over
/// a scene of extent [0, 1], so i runs from −kMortonBitsPerAxis (the finest) to −1 (the root's plane).
TRBVH_HD int plane_importance(int bit) { return bit / 3 - kMortonBitsPerAxis; }

/// The real cube root of x >= 0, as one fixed sequence of IEEE operations so that host and device agree:
/// x = f·2^(3q + r) with f in [1, 2), r in {0, 1, 2}; cbrt(f·2^r) starts from a quadratic in f times
/// 2^(r/3) (0.13% off) and takes 2 Newton steps (then within 2 ulps); times 2^q.
TRBVH_HD float cube_root(float x) {
    using namespace split_detail;
    if (!(x > 0.0f)) return 0.0f;
    int bias = 0;
    if (x < FLT_MIN) {  // subnormal: scale by 2^24 (exact) into the normal range
        x *= 16777216.0f;
        bias = -8;
    }
    const int e = static_cast<int>(float_bits(x) >> 23) - 127;
    const int r = ((e % 3) + 3) % 3;
    const int q = (e - r) / 3 + bias;
    const float f = bits_float((float_bits(x) & 0x007fffffu) | 0x3f800000u);
    const float g = f * static_cast<float>(1 << r);
#if defined(__CUDA_ARCH__)
    const float root_of_two_r = r == 0 ? 1.0f : (r == 1 ? 1.25992105f : 1.58740105f);
#else  // the same floats from a table: on a CPU a branch on r mispredicts for about every other triangle
    constexpr float kRootsOfTwo[3] = {1.0f, 1.25992105f, 1.58740105f};
    const float root_of_two_r = kRootsOfTwo[r];
#endif
    constexpr float kOneThird = 0.333333343f;  // the float nearest 1/3: a product, cheaper than a quotient
    float y = ((-0.05864003f * f + 0.43357731f) * f + 0.62634222f) * root_of_two_r;
    for (int k = 0; k < 2; ++k) y = ((y + y) + g / (y * y)) * kOneThird;
    return y * power_of_two(q);
}

/// Eq. 6: p_t = (X^i · (A_aabb − A_ideal))^Y with X = 2, Y = 1/3; 0 for a triangle inside one cell of the
/// grid (it crosses no median plane) or without excess area. A_aabb is the full surface area, as Eq. 5's
/// A_ideal is.
TRBVH_HD float split_priority(const MortonGrid& grid, Vec3 a, Vec3 b, Vec3 c) {
    const Aabb box = triangle_box(a, b, c);
    SplitPlane plane;
    const int bit = median_plane(grid, box, plane);
    if (bit < 0) return 0.0f;
    const float area = box.half_area();
    const float excess = (area + area) - ideal_area(a, b, c);
    if (!(excess > 0.0f)) return 0.0f;
    return cube_root(excess * split_detail::power_of_two(plane_importance(bit)));
}

/// s_t = ⌊D·p_t⌋ of §5.1 (D >= 0 finite, p_t >= 0), saturated at `cap` <= INT32_MAX (a count above the budget
/// only needs to be known as such; budgets stay below 2^30). Saturated in double and truncated to int32, so that
/// the CPU's sums of it over all triangles vectorize.
TRBVH_HD std::int64_t split_count(double d, float priority, std::int64_t cap) {
    const double s = d * static_cast<double>(priority);
    const double c = static_cast<double>(cap);
    return static_cast<std::int32_t>(s < c ? s : c);  // s >= 0: truncation is ⌊s⌋
}

/// p_t in fixed point relative to 2^e_max, where p_max < 2^e_max (frexp's exponent of the largest p_t),
/// rounded up: ⌊p_t·2^(32 − e_max)⌋ + 1 for p_t > 0, at most 2^32 + 1. An integer sum of these bounds
/// Σp_t·2^(32 − e_max) from above in any order: Eq. 3's D_min stays a lower bound, and every device and
/// thread count gets the same D_min.
TRBVH_HD std::uint64_t priority_fixed_point(float priority, int e_max) {
    if (!(priority > 0.0f)) return 0;
    return static_cast<std::uint64_t>(static_cast<double>(priority) * split_detail::double_power_of_two(32 - e_max)) +
           1u;
}

/// Σp_t from a sum of priority_fixed_point() terms: the sum times 2^(e_max − 32).
TRBVH_HD double priority_sum_of_fixed_point(std::uint64_t sum, int e_max) {
    return static_cast<double>(sum) * split_detail::double_power_of_two(e_max - 32);
}

/// The plane a split task cuts `box` at (§5.2): the most important spatial-median plane it crosses; a
/// box within one cell of the grid is cut at the middle of its longest axis instead. False when the box
/// is too thin to cut.
TRBVH_HD bool split_plane(const MortonGrid& grid, const Aabb& box, SplitPlane& plane) {
    using split_detail::axis_of;
    if (median_plane(grid, box, plane) >= 0) return true;
    int axis = 0;
    float widest = box.hi.x - box.lo.x;
    if (box.hi.y - box.lo.y > widest) axis = 1, widest = box.hi.y - box.lo.y;
    if (box.hi.z - box.lo.z > widest) axis = 2;
    const float lo = axis_of(box.lo, axis), hi = axis_of(box.hi, axis);
    const float middle = 0.5f * lo + 0.5f * hi;
    if (!(lo < middle && middle < hi)) return false;
    plane = {axis, middle};
    return true;
}

/// Whether `box` holds all of triangle (a, b, c), as a triangle's own box does: then no plane of the box cuts
/// it, and the part of the triangle inside the box is the whole triangle.
TRBVH_HD bool box_holds_triangle(Vec3 a, Vec3 b, Vec3 c, const Aabb& box) {
    const Aabb t = triangle_box(a, b, c);
    return box.lo.x <= t.lo.x && box.lo.y <= t.lo.y && box.lo.z <= t.lo.z && t.hi.x <= box.hi.x &&
           t.hi.y <= box.hi.y && t.hi.z <= box.hi.z;
}

/// Splits the part of triangle (a, b, c) inside `box` at `plane` (§5.1: the triangle is clipped, not
/// just the box): `below` bounds the part with coordinate <= position, `above` the part >= position.
/// False when either side holds none of the triangle (rounding in a box a few ulps wide).
TRBVH_HD bool split_triangle_box(Vec3 a, Vec3 b, Vec3 c, const Aabb& box, SplitPlane plane, Aabb& below,
                                 Aabb& above) {
    using namespace split_detail;
    Polygon buffers[2];
    const Polygon& poly = clip_to_box(a, b, c, box, buffers[0], buffers[1]);
    SplitBounds parts{plane.axis, plane.position};
    if (poly.n == 0) return false;
    DVec3 p = poly.v[0];
    for (int i = 0; i < poly.n; ++i) {
        const DVec3 q = poly.v[i + 1 == poly.n ? 0 : i + 1];
        parts.add(p, q);
        p = q;
    }
    return parts.finish(box, below, above);
}

/// split_triangle_box for a box that holds the whole triangle (box_holds_triangle): the clip keeps the three
/// vertices as they are, so the split takes them from registers, with the same result.
TRBVH_HD bool split_whole_triangle_box(Vec3 a, Vec3 b, Vec3 c, const Aabb& box, SplitPlane plane, Aabb& below,
                                       Aabb& above) {
    using namespace split_detail;
    const DVec3 da = to_double(a), db = to_double(b), dc = to_double(c);
    SplitBounds parts{plane.axis, plane.position};
    parts.add(da, db);
    parts.add(db, dc);
    parts.add(dc, da);
    return parts.finish(box, below, above);
}

/// The length of a box's longest axis, w of §5.1.
TRBVH_HD float longest_axis(const Aabb& box) {
    return fmax_hd(fmax_hd(box.hi.x - box.lo.x, box.hi.y - box.lo.y), box.hi.z - box.lo.z);
}

/// §5.1: of the s − 1 splits left after a task's own, the first piece gets
/// s_a = ⌊(s − 1)·w_a/(w_a + w_b) + ½⌋ and the second s_b = s − 1 − s_a.
TRBVH_HD int first_piece_splits(int s, float wa, float wb) {
    const double total = static_cast<double>(wa) + static_cast<double>(wb);
    if (!(total > 0.0)) return 0;
    const int sa = static_cast<int>(static_cast<double>(s - 1) * static_cast<double>(wa) / total + 0.5);  // ⌊⌋ of >= 0
    return sa < 0 ? 0 : (sa > s - 1 ? s - 1 : sa);
}

/// A split task of §5.1: a box holding part of triangle `prim`, to be split `splits` more times.
struct SplitTask {
    Aabb box;
    std::int32_t prim;
    std::int32_t splits;
};

namespace split_detail {
/// One split task (§5.1), its box cut by split_triangle_box or, with `kWhole` (a box that holds the whole
/// triangle), by split_whole_triangle_box; then the pieces' triangle and their share of the splits left.
template <bool kWhole>
TRBVH_HD bool split_task_cut_by(const MortonGrid& grid, Vec3 a, Vec3 b, Vec3 c, const SplitTask& task,
                                SplitTask& first, SplitTask& second) {
    SplitPlane plane;
    if (!split_plane(grid, task.box, plane)) return false;
    const bool cut = kWhole ? split_whole_triangle_box(a, b, c, task.box, plane, first.box, second.box)
                            : split_triangle_box(a, b, c, task.box, plane, first.box, second.box);
    if (!cut) return false;
    const int sa = first_piece_splits(task.splits, longest_axis(first.box), longest_axis(second.box));
    first.prim = second.prim = task.prim;
    first.splits = sa;
    second.splits = task.splits - 1 - sa;
    return true;
}
}  // namespace split_detail

/// Processes one task with splits >= 1: cuts its box at its plane into `first` (below) and `second`
/// (above) and hands them the remaining splits. The region of a task is the triangle's box cut by the
/// planes of its ancestors; since that region is an axis-aligned box and the task's box bounds the
/// triangle's part in it, the part equals the triangle clipped to the task's box, so a task needs no more
/// than its box. False when the box cannot be cut; the caller then keeps it as one reference.
TRBVH_HD bool split_task(const MortonGrid& grid, Vec3 a, Vec3 b, Vec3 c, const SplitTask& task, SplitTask& first,
                         SplitTask& second) {
    return split_detail::split_task_cut_by<false>(grid, a, b, c, task, first, second);
}

/// split_task for a task whose box holds the whole triangle (box_holds_triangle, e.g. a triangle's first
/// task): the same pieces, without the clip.
TRBVH_HD bool split_whole_triangle_task(const MortonGrid& grid, Vec3 a, Vec3 b, Vec3 c, const SplitTask& task,
                                        SplitTask& first, SplitTask& second) {
    return split_detail::split_task_cut_by<true>(grid, a, b, c, task, first, second);
}

/// split_task, or split_whole_triangle_task where the task's box holds the whole triangle: the same pieces, the
/// clip only where it cuts. For a caller that runs its tasks one at a time; a GPU warp whose lanes took
/// different paths would run both, so the split kernel's pool calls split_task alone.
TRBVH_HD bool split_task_clipping_if_needed(const MortonGrid& grid, Vec3 a, Vec3 b, Vec3 c, const SplitTask& task,
                                            SplitTask& first, SplitTask& second) {
    return box_holds_triangle(a, b, c, task.box) ? split_whole_triangle_task(grid, a, b, c, task, first, second)
                                                 : split_task(grid, a, b, c, task, first, second);
}

}  // namespace trbvh
