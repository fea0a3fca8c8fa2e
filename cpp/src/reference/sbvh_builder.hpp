// SBVH, the paper's baseline with splitting (Table 4): the top-down build of Stich et al. 2009 that
// weighs, at every node, the best object split (the full sweep of SweepSAH) against the best spatial
// split, which duplicates the references straddling its plane. Spatial splits are tried only where the
// object split's children overlap by more than α·A(root) (Stich et al.'s restriction of split attempts;
// α = 1e-5 in the paper's §6), and each straddling reference is "unsplit" into one child when that is
// cheaper (their reference unsplitting).
//
// Memory is bounded: a build makes at most floor((sbvh_reference_limit - 1)·m) extra references. The
// allowance is handed down the tree: a node keeps what its spatial split used and divides the rest
// between its children in proportion to their references, so the tree does not depend on which thread
// builds what.
#pragma once

#include "cpu/binary_tree.hpp"
#include "cpu/parallel.hpp"
#include "trbvh/config.hpp"
#include "trbvh/mesh.hpp"

namespace trbvh::cpu {

/// Builds `tree` down to one reference per leaf and fits it. `refs` comes in as one reference per
/// triangle of `mesh` and leaves as the SBVH's references, leaf k holding reference k.
void build_sbvh_tree(const MeshView& mesh, References& refs, const BuildConfig& config, int threads,
                     BinaryTree& tree, StageTimer& timer);

}  // namespace trbvh::cpu
