// SBVH's spatial split (Stich et al. 2009): the node's box is cut into equal bins along each axis;
// every reference is chopped into the bins it spans, each piece bounded by the part of its triangle in
// that bin (polygon clipping, polygon_clipping.hpp); a reference counts as entering its first bin and
// leaving its last. A sweep over the bin planes then prices every plane by SAH,
// A(L)·N(entered left) + A(R)·N(left right), with the straddling references in both children.
#pragma once

#include <cstdint>
#include <vector>

#include "reference/object_split_sweep.hpp"
#include "trbvh/mesh.hpp"

namespace trbvh::cpu {

/// Bins per axis: 2n for a node of n references, within [kMinSpatialBins, kSpatialBins]. More bins find
/// better planes at a linear cost in chopping long references; a small node needs few.
constexpr int kSpatialBins = 64;
constexpr int kMinSpatialBins = 8;

/// A triangle's corners, gathered once per build so that clipping reads them from one place.
struct Triangle {
    Vec3 a, b, c;
};

std::vector<Triangle> triangle_corners(const MeshView& mesh, int threads);

struct SpatialSplit {
    bool found = false;
    int axis = 0;
    float position = 0;  ///< the plane x[axis] = position
    double cost = 0;     ///< A(L)·N(L) + A(R)·N(R) in half areas, straddlers counted on both sides
};

/// The best bin plane over all axes for a node of n items whose boxes make up `node_box`; items carry
/// ids into `triangles`. Only planes with references on both sides count. Ties go to the lowest axis,
/// then the lowest plane.
SpatialSplit find_spatial_split(const SweepItem* items, std::int32_t n, const Aabb& node_box,
                                const Triangle* triangles);

/// The boxes of the parts of a reference below and above x[axis] = position (either may be empty).
void split_reference(const Triangle* triangles, const SweepItem& item, int axis, float position, Aabb& below,
                     Aabb& above);

}  // namespace trbvh::cpu
