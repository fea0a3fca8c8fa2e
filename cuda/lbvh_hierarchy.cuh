// Stage 3 on the GPU: the LBVH topology of Karras 2012 from the sorted Morton codes, one thread per
// internal node (core/karras_hierarchy.hpp), which also writes its N(n), the length of its range (the fit
// reads it to tell which nodes lie within one block's leaves); leaf k takes the box and triangle of sorted
// reference k.
// The reference boxes are read from `ref_box`, which may be the first m entries of the tree's own box
// array (DeviceTree), which the leaves' boxes do not overlap.
#pragma once

#include <cstdint>

#include "device_tree.cuh"

namespace trbvh::cuda {

void lbvh_hierarchy(const std::uint64_t* sorted_codes, const std::int32_t* sorted_refs, const Aabb* ref_box,
                    const std::int32_t* ref_prim, const TreeView& tree);

}  // namespace trbvh::cuda
