// SweepSAH, the paper's baseline without splitting (Table 3): the greedy top-down full sweep of
// MacDonald & Booth 1990. Every node takes the object split of least SAH over all split planes of all
// three axes (object_split_sweep.hpp), down to one reference per leaf; the Eq. 2 leaf collapse (§3.1)
// is left to the caller, as for LBVH.
#pragma once

#include "cpu/binary_tree.hpp"
#include "cpu/parallel.hpp"
#include "trbvh/config.hpp"

namespace trbvh::cpu {

/// Builds `tree` over `refs` and fits its boxes, N(n) and C(n). Subtrees are built in parallel
/// (OpenMP tasks); the tree does not depend on the thread count.
void build_sweep_sah_tree(const References& refs, const BuildConfig& config, int threads, BinaryTree& tree,
                          StageTimer& timer);

}  // namespace trbvh::cpu
