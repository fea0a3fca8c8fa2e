// Stage 3 on the GPU: the LBVH topology of Karras 2012 from the sorted Morton codes, one thread per
// internal node (core/karras_hierarchy.hpp); leaf k takes the box and triangle of sorted reference k.
#pragma once

#include <cstdint>

#include "device_tree.cuh"

namespace trbvh::cuda {

void lbvh_hierarchy(const std::uint64_t* sorted_codes, const std::int32_t* sorted_refs, const DeviceReferences& refs,
                    const TreeView& tree);

}  // namespace trbvh::cuda
