#include "cpu/binary_tree.hpp"

namespace trbvh::cpu {

void BinaryTree::resize(std::int32_t m) {
    num_leaves = m;
    const std::size_t nodes = static_cast<std::size_t>(num_nodes());
    const std::size_t internal = static_cast<std::size_t>(num_internal());
    left.assign(internal, -1);
    right.assign(internal, -1);
    parent.assign(nodes, -1);
    box.assign(nodes, Aabb::empty());
    area.assign(nodes, 0.0f);
    count.assign(nodes, 0);
    cost.assign(nodes, 0.0f);
    leaf_ref.assign(static_cast<std::size_t>(m), -1);
}

}  // namespace trbvh::cpu
