#include "cpu/binary_tree.hpp"

namespace trbvh::cpu {

void BinaryTree::resize(std::int32_t m) {
    num_leaves = m;
    range_numbered = false;
    const std::size_t nodes = static_cast<std::size_t>(num_nodes());
    const std::size_t internal = static_cast<std::size_t>(num_internal());
    left.resize(internal);
    right.resize(internal);
    parent.resize(nodes);
    box.resize(nodes);
    area.resize(nodes);
    count.resize(nodes);
    cost.resize(nodes);
    final_size.resize(nodes);
    leaf_ref.resize(static_cast<std::size_t>(m));
    if (nodes > 0) parent[0] = -1;
}

}  // namespace trbvh::cpu
