// The full SAH sweep over object partitions of MacDonald & Booth 1990, shared by SweepSAH and SBVH's
// object split (Stich et al. 2009): with the references of a node sorted by centroid along each axis,
// every split plane, i.e. every cut of a sorted order between two distinct centroids, is priced by SAH,
// A(L)·N(L) + A(R)·N(R), from one suffix sweep of boxes and one prefix sweep. A plane classifies
// references by centroid (the paper, §2), so references of equal centroid along the axis stay on one
// side: cutting a run of equal centroids would part them by id alone, a partition no plane makes.
//
// The orders are computed once per build and then kept: a node's three orders are partitioned stably
// into its children's, so that no node sorts again (O(n log n) in all for a balanced tree).
#pragma once

#include <array>
#include <cstdint>
#include <cstring>
#include <vector>

#include "trbvh/core/aabb.hpp"

namespace trbvh::cpu {

/// One reference as the sweep sees it: its box and an id that is unique within any node (the reference
/// index for SweepSAH, the triangle id for SBVH) and breaks ties between equal centroids.
struct SweepItem {
    Aabb box;
    std::int32_t id;
};

inline float axis_of(const Vec3& v, int axis) { return axis == 0 ? v.x : (axis == 1 ? v.y : v.z); }

/// The sort key of a box along `axis`: twice its centroid, as an unsigned integer that orders like the
/// float (-0 counted as +0), so that sorting and partitioning compare exactly the same values.
inline std::uint32_t centroid_key(const Aabb& box, int axis) {
    float c = axis_of(box.lo, axis) + axis_of(box.hi, axis);
    if (c == 0.0f) c = 0.0f;
    std::uint32_t bits;
    std::memcpy(&bits, &c, sizeof bits);
    return (bits & 0x80000000u) ? ~bits : (bits | 0x80000000u);
}

/// The total order of the sweep along `axis`: centroid, then id.
inline bool sweep_before(const SweepItem& a, const SweepItem& b, int axis) {
    const std::uint32_t ka = centroid_key(a.box, axis), kb = centroid_key(b.box, axis);
    return ka < kb || (ka == kb && a.id < b.id);
}

using SweepOrders = std::array<std::vector<SweepItem>, 3>;

/// The three orders of `items` (given in increasing id order) along x, y and z, by a stable radix sort.
SweepOrders sorted_by_centroid(const std::vector<SweepItem>& items, int threads);

/// The best object split of a node: the first `position` items of orders[axis] go left, the rest right.
struct ObjectSplit {
    int axis = 0;
    std::int32_t position = 1;
    double cost = 0;  ///< A(L)·N(L) + A(R)·N(R) in half areas
};

/// Sweeps every split plane of a node of n >= 2 items, on each axis the cuts of orders[axis] between
/// distinct centroids; `scratch` holds n floats. Ties go to the lowest axis, then to the position
/// nearest the middle. A node with no plane (all centroids equal on every axis) is halved in the order
/// along x, so that a pile of identical boxes is halved rather than peeled one by one.
ObjectSplit find_object_split(const std::array<const SweepItem*, 3>& orders, std::int32_t n, float* scratch);

/// The union of the boxes of items[0..n).
Aabb bounds_of(const SweepItem* items, std::int32_t n);

/// Reorders items[0..n), one of a node's orders, so that the items before `pivot` in the order along
/// `split_axis` come first, each side keeping its order; `scratch` holds n items.
void partition_stable(SweepItem* items, std::int32_t n, int split_axis, const SweepItem& pivot, SweepItem* scratch);

}  // namespace trbvh::cpu
