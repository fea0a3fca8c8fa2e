// The intermediate tree (one reference per leaf, §3.1) as plain arrays, the way the treelet code reads and
// rewrites it on either backend. Node ids follow cpu/binary_tree.hpp: internal nodes in [0, m−1) with the
// root at 0, leaves from m−1 on.
#pragma once

#include <cstdint>

#include "trbvh/core/aabb.hpp"
#include "trbvh/core/hd.hpp"

namespace trbvh {

struct TreeArrays {
    std::int32_t* left;    ///< children of internal nodes
    std::int32_t* right;
    std::int32_t* parent;  ///< -1 at the root
    Aabb* box;
    float* area;           ///< half surface area of box, kept apart for treelet formation (§4.5)
    std::int32_t* count;   ///< N(n): references under the node
    float* cost;           ///< C(n) of Eq. 2
    std::int32_t num_internal;

    TRBVH_HD bool is_leaf(std::int32_t node) const { return node >= num_internal; }
};

}  // namespace trbvh
