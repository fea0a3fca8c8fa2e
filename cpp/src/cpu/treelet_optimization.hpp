// Stage 5 (§4.6): rounds of treelet optimization over the intermediate tree. Each round is one parallel
// bottom-up traversal (cpu/bottom_up_traversal.hpp); every node whose subtree holds at least γ references
// becomes a treelet root and is restructured (core/treelet.hpp) once its whole subtree is done, every
// other node only refreshes its C(n). γ is multiplied by gamma_growth after each round.
//
// The result does not depend on the thread count or on which thread reaches a node first: a node is
// processed only after all of its descendants, its treelet reads and writes nothing outside its own
// subtree, and the set of treelet roots and their order along every path are fixed by the tree, so each
// subtree's state when its root is processed is a function of the input alone.
#pragma once

#include "cpu/binary_tree.hpp"
#include "trbvh/config.hpp"

namespace trbvh::cpu {

/// Which form of core/treelet.hpp restructures the treelets; both give bit-identical trees.
enum class TreeletForm {
    OneThread,     ///< the one-thread DP (the faster on the CPU)
    EmulatedWarp,  ///< the paper's warp form on a 32-lane emulation, the GPU code's oracle
};

/// Runs config.rounds rounds with treelets of config.treelet_size leaves. `tree` must be fitted (boxes,
/// areas, N and C up to date, as bottom_up_fit leaves it) and stays so.
void optimize_treelets(BinaryTree& tree, const BuildConfig& config, int threads,
                       TreeletForm form = TreeletForm::OneThread);

}  // namespace trbvh::cpu
