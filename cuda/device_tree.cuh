// The intermediate binary tree on the device, numbered as the CPU's cpu::BinaryTree: internal nodes in
// [0, m-1) with the root at 0, leaf k at m-1+k (for m = 1 the root is the single leaf). Leaves hold one
// triangle reference each (§3.1); box, half area, N(n) and C(n) of Eq. 2 are kept per node.
#pragma once

#include <cstdint>

#include "device_memory.hpp"
#include "trbvh/core/aabb.hpp"

namespace trbvh::cuda {

/// Raw pointers into a DeviceTree, passed to kernels by value.
struct TreeView {
    std::int32_t m;           ///< leaves
    std::int32_t* left;       ///< m-1
    std::int32_t* right;      ///< m-1
    std::int32_t* parent;     ///< 2m-1, -1 at the root
    Aabb* box;                ///< 2m-1
    float* area;              ///< m-1, half surface area of an internal node's box (leaves' are never read)
    std::int32_t* count;      ///< 2m-1, N(n)
    float* cost;              ///< 2m-1, C(n)
    std::int32_t* leaf_prim;  ///< m, the triangle of leaf k

    __host__ __device__ bool is_leaf(std::int32_t node) const { return node >= m - 1; }
    __host__ __device__ std::int32_t num_nodes() const { return 2 * m - 1; }
};

/// Triangle references (box + triangle id): the boxes the builder partitions (§5 makes several per triangle).
/// The boxes of m references lie in the first m entries of `box`; when it holds 2m, the tree built over
/// them takes it over as its own box array (see DeviceTree), so that they need no memory of their own.
struct DeviceReferences {
    DeviceBuffer<Aabb> box;
    DeviceBuffer<std::int32_t> prim;
    /// One Aabb (over doubled centroids) the LBVH's Morton grid spans, when pre-splitting chose it (§5.2);
    /// empty means the bounds of these references' doubled centroids.
    DeviceBuffer<Aabb> morton_bounds;
    std::size_t size() const { return prim.size(); }
};

/// The tree's box of node j is box[j + 1]: box[0, m) is free for the m reference boxes the tree is built
/// from, and box[m, 2m) holds the leaves, so that the hierarchy can move the references into the leaves.
struct DeviceTree {
    std::int32_t m = 0;
    DeviceBuffer<std::int32_t> left, right, parent;
    DeviceBuffer<Aabb> box;  ///< 2m entries, node j at j + 1
    DeviceBuffer<float> area;
    DeviceBuffer<std::int32_t> count;
    DeviceBuffer<float> cost;
    DeviceBuffer<std::int32_t> leaf_prim;

    /// A tree over `refs`, taking over their box array when it has room for the tree's (2m entries).
    explicit DeviceTree(DeviceReferences& refs)
        : m(static_cast<std::int32_t>(refs.size())),
          left(m > 1 ? m - 1 : 0, "tree children"),
          right(m > 1 ? m - 1 : 0, "tree children"),
          parent(2 * static_cast<std::size_t>(m) - 1, "tree parents"),
          box(refs.box.size() >= 2 * refs.size() ? std::move(refs.box)
                                                 : DeviceBuffer<Aabb>(2 * refs.size(), "tree boxes")),
          area(m > 1 ? m - 1 : 0, "tree areas"),
          count(2 * static_cast<std::size_t>(m) - 1, "tree counts"),
          cost(2 * static_cast<std::size_t>(m) - 1, "tree costs"),
          leaf_prim(static_cast<std::size_t>(m), "tree leaf triangles") {}

    TreeView view() const {
        return {m, left.data(), right.data(), parent.data(), box.data() + 1, area.data(), count.data(), cost.data(),
                leaf_prim.data()};
    }
};

}  // namespace trbvh::cuda
