// Boxes in the device's arrays read and written as three 8-byte words instead of six 4-byte ones. An Aabb
// is 24 bytes with the alignment of a float, so the compiler moves it a float at a time; every array of
// boxes on the device starts 8-byte aligned (the pool allocates on 256-byte boundaries, and a tree's nodes
// begin one box into theirs), so each box is. Half the instructions, and a warp's store of 32 consecutive
// boxes touches each sector 3 times, not 6.
#pragma once

#include <vector_types.h>

#include "trbvh/core/aabb.hpp"

namespace trbvh::cuda {

__device__ __forceinline__ Aabb load_box(const Aabb* p) {
    const float2* w = reinterpret_cast<const float2*>(p);
    const float2 a = w[0], b = w[1], c = w[2];
    return {{a.x, a.y, b.x}, {b.y, c.x, c.y}};
}

__device__ __forceinline__ void store_box(Aabb* p, const Aabb& box) {
    float2* w = reinterpret_cast<float2*>(p);
    w[0] = make_float2(box.lo.x, box.lo.y);
    w[1] = make_float2(box.lo.z, box.hi.x);
    w[2] = make_float2(box.hi.y, box.hi.z);
}

}  // namespace trbvh::cuda
