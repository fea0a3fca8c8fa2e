#include "reference/spatial_split.hpp"

#include <algorithm>
#include <array>

#include "reference/polygon_clipping.hpp"

namespace trbvh::cpu {

namespace {

/// The bin planes of one axis: plane j at lo + extent·j/B, j = 0..B, monotone in j.
struct BinPlanes {
    float lo, extent;
    int bins;

    float plane(int j) const { return lo + extent * (static_cast<float>(j) / static_cast<float>(bins)); }

    int estimate(float x) const {
        const int j = static_cast<int>((x - lo) / extent * static_cast<float>(bins));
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

ConvexPolygon reference_polygon(const MeshView& mesh, const SweepItem& item) {
    const std::uint32_t f = static_cast<std::uint32_t>(item.id);
    return triangle_in_box(mesh.vertex(mesh.index(f, 0)), mesh.vertex(mesh.index(f, 1)),
                           mesh.vertex(mesh.index(f, 2)), item.box);
}

struct AxisBins {
    std::array<Aabb, kSpatialBins> box;
    std::array<std::int32_t, kSpatialBins> enter, exit;
};

/// Adds a reference spanning bins first..last to `bins`, one piece per bin: the part of `poly` (the
/// reference's polygon) between the bin's planes, within the reference's box.
void chop_into_bins(const ConvexPolygon& poly, const Aabb& box, int axis, const BinPlanes& planes, int first,
                    int last, AxisBins& bins) {
    if (poly.n == 0) {
        for (int j = first; j <= last; ++j)
            bins.box[j].grow(slab_of(box, axis, planes.plane(j), planes.plane(j + 1)));
        return;
    }
    ConvexPolygon parts[2] = {poly, {}}, below;
    int rest = 0;
    for (int j = first; j < last; ++j) {
        split_polygon(parts[rest], axis, planes.plane(j + 1), below, parts[1 - rest]);
        bins.box[j].grow(polygon_bounds_within(below, box));
        rest = 1 - rest;
    }
    bins.box[last].grow(polygon_bounds_within(parts[rest], box));
}

}  // namespace

SpatialSplit find_spatial_split(const SweepItem* items, std::int32_t n, const Aabb& node_box, const MeshView& mesh) {
    const int num_bins = std::min(kSpatialBins, std::max(kMinSpatialBins, 2 * n));
    std::array<AxisBins, 3> bins;
    std::array<BinPlanes, 3> planes;
    std::array<bool, 3> usable;
    for (int axis = 0; axis < 3; ++axis) {
        bins[axis].box.fill(Aabb::empty());
        bins[axis].enter.fill(0);
        bins[axis].exit.fill(0);
        planes[axis] = {axis_of(node_box.lo, axis), axis_of(node_box.hi, axis) - axis_of(node_box.lo, axis),
                        num_bins};
        usable[axis] = planes[axis].extent > 0;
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
                poly = reference_polygon(mesh, items[i]);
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

void split_reference(const MeshView& mesh, const SweepItem& item, int axis, float position, Aabb& below,
                     Aabb& above) {
    const ConvexPolygon poly = reference_polygon(mesh, item);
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

}  // namespace trbvh::cpu
