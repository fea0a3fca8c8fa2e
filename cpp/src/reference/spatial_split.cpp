#include "reference/spatial_split.hpp"

#include <algorithm>
#include <array>

#include "reference/polygon_clipping.hpp"

namespace trbvh::cpu {

namespace {

/// The bin planes of one axis: plane j at lo + extent·j/B, j = 0..B, monotone in j.
struct BinPlanes {
    int bins = 0;
    float lo = 0, scale = 0;  ///< scale = B / extent, for a first guess of a bin
    std::array<float, kSpatialBins + 1> at;

    BinPlanes() = default;
    BinPlanes(float lo_, float extent, int bins_) : bins(bins_), lo(lo_), scale(static_cast<float>(bins_) / extent) {
        for (int j = 0; j <= bins; ++j) at[j] = lo + extent * (static_cast<float>(j) / static_cast<float>(bins));
    }

    float plane(int j) const { return at[j]; }

    int estimate(float x) const {
        const int j = static_cast<int>((x - lo) * scale);
        return std::min(std::max(j, 0), bins - 1);
    }

    /// The bin a box starting at x enters: plane(j) <= x < plane(j+1).
    int first_bin(float x) const {
        int j = estimate(x);
        while (j > 0 && x < plane(j)) --j;
        while (j < bins - 1 && x >= plane(j + 1)) ++j;
        return j;
    }

    /// The bin a box ending at x leaves: plane(j) < x <= plane(j+1), so that a box ending on a plane
    /// lies wholly below it, as the partition treats it.
    int last_bin(float x) const {
        int j = estimate(x);
        while (j > 0 && x <= plane(j)) --j;
        while (j < bins - 1 && x > plane(j + 1)) ++j;
        return j;
    }
};

/// `box` cut to lo <= x[axis] <= hi: the bound used when clipping leaves no polygon (rounding).
Aabb slab_of(Aabb box, int axis, float lo, float hi) {
    set_axis(box.lo, axis, std::max(axis_of(box.lo, axis), lo));
    set_axis(box.hi, axis, std::min(axis_of(box.hi, axis), hi));
    return box.is_empty() ? Aabb::empty() : box;
}

ConvexPolygon reference_polygon(const Triangle* triangles, const SweepItem& item) {
    const Triangle& t = triangles[item.id];
    return triangle_in_box(t.a, t.b, t.c, item.box);
}

struct AxisBins {
    std::array<Aabb, kSpatialBins> box;
    std::array<std::int32_t, kSpatialBins> enter, exit;
};

/// Adds a reference spanning bins first..last to `bins`, one piece per bin: the bounds of the part of
/// `poly` (the reference's polygon) between the bin's planes, within the reference's box. The part of a
/// convex polygon in a slab has for corners the polygon's corners inside it and the crossings of its
/// edges with the slab's two planes, so one walk around the edges finds every piece.
void chop_into_bins(const ConvexPolygon& poly, const Aabb& box, int axis, const BinPlanes& planes, int first,
                    int last, AxisBins& bins) {
    if (poly.n == 0) {
        for (int j = first; j <= last; ++j)
            bins.box[j].grow(slab_of(box, axis, planes.plane(j), planes.plane(j + 1)));
        return;
    }
    std::array<BoundsD, kSpatialBins> piece;
    for (int j = first; j <= last; ++j) piece[j] = BoundsD::empty();
    const auto bin_of = [&](double x) {
        return std::min(std::max(planes.first_bin(static_cast<float>(x)), first), last);
    };
    for (int i = 0; i < poly.n; ++i) {
        const Point3d& p = poly.v[i];
        const Point3d& q = poly.v[i + 1 == poly.n ? 0 : i + 1];
        const double pa = coord(p, axis), qa = coord(q, axis);
        const int bp = bin_of(pa), bq = bin_of(qa);
        piece[bp].grow(p);
        if (bp > first && pa <= planes.plane(bp)) piece[bp - 1].grow(p);  // a corner on a plane
        for (int k = std::min(bp, bq) + 1; k <= std::max(bp, bq); ++k) {
            const double plane = planes.plane(k);
            if ((pa < plane && plane < qa) || (qa < plane && plane < pa)) {
                const Point3d x = plane_crossing(p, q, axis, plane);
                piece[k - 1].grow(x);
                piece[k].grow(x);
            }
        }
    }
    for (int j = first; j <= last; ++j) bins.box[j].grow(piece[j].nearest_within(box));
}

}  // namespace

SpatialSplit find_spatial_split(const SweepItem* items, std::int32_t n, const Aabb& node_box,
                                const Triangle* triangles) {
    const int num_bins = std::min(kSpatialBins, std::max(kMinSpatialBins, 2 * n));
    std::array<AxisBins, 3> bins;
    std::array<BinPlanes, 3> planes;
    std::array<bool, 3> usable;
    for (int axis = 0; axis < 3; ++axis) {
        bins[axis].box.fill(Aabb::empty());
        bins[axis].enter.fill(0);
        bins[axis].exit.fill(0);
        const float extent = axis_of(node_box.hi, axis) - axis_of(node_box.lo, axis);
        usable[axis] = extent > 0;
        if (usable[axis]) planes[axis] = BinPlanes(axis_of(node_box.lo, axis), extent, num_bins);
    }
    for (std::int32_t i = 0; i < n; ++i) {
        const Aabb& box = items[i].box;
        // The polygon is clipped only for a reference that spans several bins on some axis; within one
        // bin the piece is the reference's box.
        ConvexPolygon poly;
        bool clipped = false;
        for (int axis = 0; axis < 3; ++axis) {
            if (!usable[axis]) continue;
            const int first = planes[axis].first_bin(axis_of(box.lo, axis));
            const int last = std::max(first, planes[axis].last_bin(axis_of(box.hi, axis)));
            ++bins[axis].enter[first];
            ++bins[axis].exit[last];
            if (first == last) {
                bins[axis].box[first].grow(box);
                continue;
            }
            if (!clipped) {
                poly = reference_polygon(triangles, items[i]);
                clipped = true;
            }
            chop_into_bins(poly, box, axis, planes[axis], first, last, bins[axis]);
        }
    }

    SpatialSplit best;
    for (int axis = 0; axis < 3; ++axis) {
        if (!usable[axis]) continue;
        const AxisBins& b = bins[axis];
        // Suffix sweep over bins: right_area[j], right_count[j] of the bins j..B-1.
        std::array<float, kSpatialBins> right_area;
        std::array<std::int64_t, kSpatialBins> right_count;
        Aabb right = Aabb::empty();
        std::int64_t exits = 0;
        for (int j = num_bins - 1; j >= 1; --j) {
            right.grow(b.box[j]);
            exits += b.exit[j];
            right_area[j] = right.half_area();
            right_count[j] = exits;
        }
        Aabb left = Aabb::empty();
        std::int64_t enters = 0;
        for (int j = 1; j < num_bins; ++j) {
            left.grow(b.box[j - 1]);
            enters += b.enter[j - 1];
            if (enters == 0 || right_count[j] == 0) continue;
            const double cost = static_cast<double>(left.half_area()) * static_cast<double>(enters) +
                                static_cast<double>(right_area[j]) * static_cast<double>(right_count[j]);
            if (!best.found || cost < best.cost) {
                best.found = true;
                best.axis = axis;
                best.position = planes[axis].plane(j);
                best.cost = cost;
            }
        }
    }
    return best;
}

void split_reference(const Triangle* triangles, const SweepItem& item, int axis, float position, Aabb& below,
                     Aabb& above) {
    const ConvexPolygon poly = reference_polygon(triangles, item);
    if (poly.n == 0) {
        below = slab_of(item.box, axis, axis_of(item.box.lo, axis), position);
        above = slab_of(item.box, axis, position, axis_of(item.box.hi, axis));
        return;
    }
    ConvexPolygon lo_part, hi_part;
    split_polygon(poly, axis, position, lo_part, hi_part);
    below = polygon_bounds_within(lo_part, item.box);
    above = polygon_bounds_within(hi_part, item.box);
}

std::vector<Triangle> triangle_corners(const MeshView& mesh, int threads) {
    const std::int64_t m = static_cast<std::int64_t>(mesh.num_faces);
    std::vector<Triangle> out(mesh.num_faces);
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::int64_t f = 0; f < m; ++f)
        out[f] = {mesh.vertex(mesh.index(f, 0)), mesh.vertex(mesh.index(f, 1)), mesh.vertex(mesh.index(f, 2))};
    return out;
}

}  // namespace trbvh::cpu
