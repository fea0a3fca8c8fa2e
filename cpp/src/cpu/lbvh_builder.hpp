// The LBVH of Karras 2012 as the paper builds it (§3.1, Fig. 3): Morton codes, sort, hierarchy and the
// bottom-up fit of boxes, N(n) and C(n). The leaf collapse is left to the caller.
#pragma once

#include "cpu/binary_tree.hpp"
#include "cpu/parallel.hpp"
#include "trbvh/config.hpp"

namespace trbvh::cpu {

void build_lbvh_tree(const References& refs, const BuildConfig& config, int threads, BinaryTree& tree,
                     StageTimer& timer);

}  // namespace trbvh::cpu
