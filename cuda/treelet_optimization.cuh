// Treelet optimization on the GPU (§4.6): each round is one kernel of per-thread bottom-up walks
// (bottom_up_walk.cuh) that start at the lowest nodes holding at least γ references, since nodes below γ
// are no treelet roots and keep their C(n). At every step each lane that is the second to reach its node
// refreshes C(n); the warp then restructures the treelets of the nodes its lanes reached, one after
// another, all 32 lanes on each (core/treelet.hpp over CudaWarp, one treelet per warp). γ is multiplied by
// gamma_growth after each round.
//
// A node is processed only after all of its descendants and its treelet touches nothing outside its own
// subtree, so the result does not depend on the order in which warps reach the nodes: it is the CPU's
// cpu::optimize_treelets, bit for bit.
#pragma once

#include "device_tree.cuh"
#include "trbvh/config.hpp"

namespace trbvh::cuda {

/// Runs config.rounds rounds with treelets of config.treelet_size leaves on a fitted tree.
void optimize_treelets(const TreeView& tree, const BuildConfig& config);

}  // namespace trbvh::cuda
