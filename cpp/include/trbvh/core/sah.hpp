// The surface area heuristic: Eq. 1 (cost of a final tree) and Eq. 2 (cost of a subtree that may still
// be collapsed into a leaf), with the paper's constants Ci = 1.2, Cl = 0, Ct = 1 as defaults.
#pragma once

#include "trbvh/core/hd.hpp"

namespace trbvh {

/// The SAH constants of Eq. 1 and 2 (Cl = 0 throughout), the paper's values by default.
struct SahParams {
    float ci = 1.2f;  ///< cost of traversing an internal node
    float ct = 1.0f;  ///< cost of one ray-triangle test
};

/// Eq. 2, leaf case: the whole subtree collapsed into one leaf of `count` references.
TRBVH_HD float collapsed_cost(const SahParams& p, float area, int count) {
    return (p.ct * area) * static_cast<float>(count);
}

/// The largest finite float: where an internal case's cost saturates.
constexpr float kMaxSubtreeCost = 3.40282347e+38f;

/// Eq. 2's internal case before the saturation below. The minimum of internal_cost over any set of nodes is
/// saturated_cost of the minimum of these (min is exact), which lets a minimum saturate once at the end.
TRBVH_HD float unsaturated_internal_cost(const SahParams& p, float area, float c_left, float c_right) {
    return (p.ci * area + c_left) + c_right;
}

/// A cost capped at the largest finite float.
TRBVH_HD float saturated_cost(float cost) { return cost < kMaxSubtreeCost ? cost : kMaxSubtreeCost; }

/// Eq. 2, internal case: a node over two subtrees of costs c_left and c_right. Saturated at the largest
/// finite float, so that a scene whose costs leave float32's range (areas of an extent beyond ~1e16 times
/// triangle counts) keeps its internal nodes: the leaf case then overflows to +inf and loses, where two
/// infinities would tie and collapse the whole tree into one leaf. Below the saturation nothing changes.
TRBVH_HD float internal_cost(const SahParams& p, float area, float c_left, float c_right) {
    return saturated_cost(unsaturated_internal_cost(p, area, c_left, c_right));
}

/// Eq. 2 for an internal node: C(n) = min(internal case, leaf case), and which case gave it. Ties go to the
/// leaf (fewer nodes, same cost).
struct SubtreeCost {
    float cost;
    bool as_leaf;
};

TRBVH_HD SubtreeCost subtree_choice(const SahParams& p, float area, int count, float c_left, float c_right) {
    const float leaf = collapsed_cost(p, area, count);
    const float inner = internal_cost(p, area, c_left, c_right);
    return leaf <= inner ? SubtreeCost{leaf, true} : SubtreeCost{inner, false};
}

/// Eq. 2: C(n).
TRBVH_HD float subtree_cost(const SahParams& p, float area, int count, float c_left, float c_right) {
    return subtree_choice(p, area, count, c_left, c_right).cost;
}

/// Whether Eq. 2 picks the leaf case for an internal node.
TRBVH_HD bool prefers_leaf(const SahParams& p, float area, int count, float c_left, float c_right) {
    return subtree_choice(p, area, count, c_left, c_right).as_leaf;
}

}  // namespace trbvh
