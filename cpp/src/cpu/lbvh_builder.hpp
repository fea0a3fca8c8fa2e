// The LBVH of Karras 2012 as the paper builds it (§3.1, Fig. 3): Morton codes, sort, hierarchy and the
// bottom-up fit of boxes, N(n) and C(n), then the leaf collapse; hierarchy and fit go by subtrees
// (lbvh_subtrees.hpp). Two ways to the same tree: as an intermediate tree for the treelet rounds to
// restructure (the collapse left to the caller), and, for the plain LBVH, straight to the final BVH.
#pragma once

#include "cpu/binary_tree.hpp"
#include "cpu/parallel.hpp"
#include "trbvh/bvh.hpp"
#include "trbvh/config.hpp"

namespace trbvh::cpu {

/// The intermediate tree, every node fitted: stages morton, sort, subtrees, top.
void build_lbvh_tree(const References& refs, const BuildConfig& config, int threads, BinaryTree& tree,
                     StageTimer& timer);

/// The final BVH's nodes and prim_ids, the same as build_lbvh_tree followed by leaf_collapse: stages morton,
/// sort, subtrees (hierarchy, fit and collapse of the subtrees below the top of the tree) and top.
void build_lbvh(const References& refs, const BuildConfig& config, int threads, Bvh& out, StageTimer& timer);

}  // namespace trbvh::cpu
