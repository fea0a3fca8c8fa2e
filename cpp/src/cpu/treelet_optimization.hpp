// Stage 5 (§4.6): rounds of treelet optimization over the intermediate tree. Every node whose subtree holds
// at least γ references is a treelet root; γ is multiplied by gamma_growth after each round.
//
// A round is the parallel bottom-up traversal with atomic counters of §4.6 (Karras 2012, as in
// cpu/bottom_up_traversal.hpp), restricted to the treelet roots: a node below γ has no treelet root under
// it, so nothing under it changes during the round and its C(n) stays valid. The walks start at the roots
// whose children are both below γ; a root is restructured (core/treelet.hpp) once both of its children
// are done, after refreshing its own C(n). Roots that are ready at the same time have disjoint subtrees,
// so each thread collects up to 16 of them and optimizes them together, one per SIMD lane
// (cpu/treelet_batch_dp.hpp).
//
// The result does not depend on the thread count, on which thread reaches a node first, or on how roots
// are grouped: a root is processed only after all roots below it, its treelet reads and writes nothing
// outside its own subtree, and the set of roots and their order along every path are fixed by the tree,
// so each subtree's state when its root is processed is a function of the input alone.
#pragma once

#include "cpu/binary_tree.hpp"
#include "trbvh/config.hpp"

namespace trbvh::cpu {

/// Which form of the treelet DP restructures the treelets; all give bit-identical trees.
enum class TreeletForm {
    Batched,       ///< up to 16 treelets at once in SIMD lanes (the fastest on the CPU)
    OneThread,     ///< core/treelet.hpp's one-thread form, one treelet at a time
    EmulatedWarp,  ///< the paper's warp form on a 32-lane emulation, the GPU code's oracle
};

/// Runs config.rounds rounds with treelets of config.treelet_size leaves. `tree` must be fitted (boxes,
/// areas, N, C and final sizes up to date, as bottom_up_fit leaves it) and stays so.
void optimize_treelets(BinaryTree& tree, const BuildConfig& config, int threads,
                       TreeletForm form = TreeletForm::Batched);

}  // namespace trbvh::cpu
