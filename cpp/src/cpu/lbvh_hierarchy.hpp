// Stage 3: the LBVH topology of Karras 2012 from sorted Morton codes, all internal nodes in parallel.
#pragma once

#include <cstdint>
#include <vector>

#include "cpu/binary_tree.hpp"

namespace trbvh::cpu {

/// Sizes `tree` for the sorted references and links every node; leaf k holds sorted_refs[k].
void lbvh_hierarchy(const NoInitVector<std::uint64_t>& sorted_codes, const NoInitVector<std::int32_t>& sorted_refs,
                    BinaryTree& tree, int threads);

}  // namespace trbvh::cpu
