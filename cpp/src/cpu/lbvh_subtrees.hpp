// The LBVH's hierarchy, fit and leaf collapse (§3.1, stages 3 to 5) in one pass over small subtrees, for the
// plain LBVH, which keeps no intermediate tree: the tree of Karras 2012 is the binary radix tree of the sorted
// keys (with the index appended to break ties), so a node over the leaves [first, last] splits where the
// highest bit in which keys first and last differ turns from 0 to 1, the pair of adjacent keys with the
// shortest common prefix (δ) in its range. The subtrees over fewer than a few thousand leaves are found from
// the root down by binary searches for that bit; each is then built as the Cartesian tree of its adjacent
// keys' δ in one pass left to right, fitted on the way (Eq. 2), and emitted in pre-order straight to its place in
// the final BVH, by one thread while its nodes are in the cache: the subtrees are taken left to right, and each
// one's place follows from the sizes of those to its left once their fits are known. The nodes above them are
// fitted and placed last. The output is the same, array for array, as build_lbvh_tree followed by leaf_collapse.
#pragma once

#include <cstdint>

#include "cpu/binary_tree.hpp"
#include "cpu/parallel.hpp"
#include "trbvh/bvh.hpp"
#include "trbvh/core/sah.hpp"
#include "trbvh/no_init_vector.hpp"

namespace trbvh::cpu {

/// Builds the final BVH's node and prim_ids arrays into `out` from the references sorted by their keys:
/// `sorted_codes` the Morton codes in order, `sorted_refs` the reference at each position. Laps "subtrees"
/// (finding, building, fitting and emitting the subtrees) and "top" (the nodes above them, and closing up the
/// references where repeats were merged).
void lbvh_subtrees(const NoInitVector<std::uint64_t>& sorted_codes, const NoInitVector<std::int32_t>& sorted_refs,
                   const References& refs, const SahParams& sah, Bvh& out, int threads, StageTimer& timer);

/// The same subtrees built and fitted into the intermediate tree instead, for the treelet rounds: every node at
/// its id in Karras numbering, with box, area, N, C and final size, as Karras 2012's node by node search
/// (core/karras_hierarchy.hpp) and bottom_up_fit give.
/// Laps "subtrees" and "top".
void lbvh_tree(const NoInitVector<std::uint64_t>& sorted_codes, const NoInitVector<std::int32_t>& sorted_refs,
               const References& refs, const SahParams& sah, BinaryTree& tree, int threads, StageTimer& timer);

}  // namespace trbvh::cpu
