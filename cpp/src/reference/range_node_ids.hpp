// Node ids of a top-down build in the BinaryTree layout (internal nodes [0, m-1), root 0, leaf k at
// m-1+k), decided by the leaf ranges alone so that the tree is the same whichever thread builds what.
//
// The numbering is Karras 2012's (§4): an internal node over the leaves [first, last] is numbered by one
// end of its range; a node split after leaf g numbers its left child g (the child's last leaf) and its
// right child g+1 (the child's first leaf). By induction, a subtree numbered by its first leaf uses the
// ids first..last-1 and one numbered by its last leaf uses first+1..last, so the root (numbered 0, the
// first leaf) hands out every id in [0, m-1) exactly once.
#pragma once

#include <cstdint>

#include "cpu/binary_tree.hpp"

namespace trbvh::cpu {

/// The id of a child over the leaves [begin, end) (half-open): the leaf itself for one leaf, else its
/// last leaf when it is a left child and its first leaf when it is a right child.
inline std::int32_t child_node_id(const BinaryTree& tree, std::int32_t begin, std::int32_t end, bool is_left) {
    if (end - begin == 1) return tree.leaf_node(begin);
    return is_left ? end - 1 : begin;
}

/// Links `node` to its children over [begin, split) and [split, end) and returns their ids.
inline void link_children(BinaryTree& tree, std::int32_t node, std::int32_t begin, std::int32_t split,
                          std::int32_t end, std::int32_t& left, std::int32_t& right) {
    left = child_node_id(tree, begin, split, true);
    right = child_node_id(tree, split, end, false);
    tree.left[node] = left;
    tree.right[node] = right;
    tree.parent[left] = node;
    tree.parent[right] = node;
}

}  // namespace trbvh::cpu
