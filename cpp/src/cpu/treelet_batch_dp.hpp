// The treelet DP (core/treelet_dp.hpp: Alg. 2 with Alg. 3's partitions, Eq. 2 costs) for a batch of
// treelets at once, one treelet per SIMD lane of the CPU. Every treelet of n leaves visits the same subsets
// and partitions in the same order, so the batch's values for one subset lie side by side and the inner
// loop is vector loads, adds, compares and selects with no gathers. This is the CPU's counterpart of the
// paper's one-treelet-per-warp parallelism (§4.4), and the CPU backend's fast path.
//
// Lane by lane the arithmetic is that of the one-thread form, in the same order (Eq. 2 evaluated by
// sah.hpp, a running minimum that keeps the earlier of equal costs), so c_opt is bit-identical to it.
// p_opt is kept only for the full set: tracking it costs three of the eight vector operations per
// partition, yet only the n−1 subsets of the final tree need it, and only when the treelet is rewritten.
// For the other subsets the batch keeps the cost of the best internal node, and TreeletBatchLane recovers
// p from it (core partition_of_cost), which gives the p of the one-thread form.
#pragma once

#include <cstdint>

#include "trbvh/core/aabb.hpp"
#include "trbvh/core/sah.hpp"
#include "trbvh/core/schedule.hpp"
#include "trbvh/core/treelet_dp.hpp"

namespace trbvh::cpu {

constexpr int kTreeletBatch = 16;

struct TreeletBatch {
    static constexpr int kSubsets = 1 << kMaxTreeletLeaves;

    // Input: leaf i of lane l (unused lanes may hold anything finite).
    alignas(64) float lo[3][kMaxTreeletLeaves][kTreeletBatch];
    alignas(64) float hi[3][kMaxTreeletLeaves][kTreeletBatch];
    alignas(64) float leaf_cost[kMaxTreeletLeaves][kTreeletBatch];
    alignas(64) std::int32_t leaf_count[kMaxTreeletLeaves][kTreeletBatch];

    // Output per subset s: A(s), N(s), c_opt[s] (for a single leaf its C) and the cost of the best internal
    // node over s, of every lane.
    alignas(64) float area[kSubsets][kTreeletBatch];
    alignas(64) std::int32_t count[kSubsets][kTreeletBatch];
    alignas(64) float cost[kSubsets][kTreeletBatch];
    alignas(64) float internal[kSubsets][kTreeletBatch];
    alignas(64) std::int32_t root_partition[kTreeletBatch];  ///< p_opt of the full set
    std::uint32_t full = 0;                                   ///< the full set of the last run

    void set_leaf(int lane, int i, const Aabb& box, float c, std::int32_t n) {
        lo[0][i][lane] = box.lo.x, lo[1][i][lane] = box.lo.y, lo[2][i][lane] = box.lo.z;
        hi[0][i][lane] = box.hi.x, hi[1][i][lane] = box.hi.y, hi[2][i][lane] = box.hi.z;
        leaf_cost[i][lane] = c;
        leaf_count[i][lane] = n;
    }
};

/// Runs the DP of n leaves (2 … 8) in every lane of `batch`.
void optimize_treelet_batch(TreeletBatch& batch, int n, const SahParams& sah);

/// One lane's DP results, read the way core/treelet_reconstruction.hpp reads a TreeletScratch.
struct TreeletBatchLane {
    const TreeletBatch& batch;
    int lane;
    SahParams sah;

    std::uint32_t partition_of(std::uint32_t s) const {
        if (s == batch.full) return static_cast<std::uint32_t>(batch.root_partition[lane]);
        return partition_of_cost(sah, s, batch.area[s][lane], [this](std::uint32_t t) { return cost_of(t); },
                                 batch.internal[s][lane]);
    }
    float cost_of(std::uint32_t s) const { return batch.cost[s][lane]; }
    std::int32_t count_of(std::uint32_t s) const { return batch.count[s][lane]; }
};

}  // namespace trbvh::cpu
