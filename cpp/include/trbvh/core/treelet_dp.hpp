// The optimal topology of a treelet's n leaves by dynamic programming: Algorithm 2 of the paper with the
// partition enumeration of Algorithm 3, costs per Eq. 2 (the collapse of a subset into one leaf
// considered), in a warp form (§4.5) and a one-thread form that give bit-identical results (and
// cpu/treelet_batch_dp.hpp, the CPU's form over 16 treelets at once, which gives them too).
//
// Subsets of leaves are bitmasks s; for each s with two or more leaves the DP keeps
//   c_opt[s]  = min(Ct·A(s)·N(s), Ci·A(s) + c_opt[p] + c_opt[s∖p]) over the partitions p (Eq. 2),
//   p_opt[s]  = the best p: the leaves of s that go to the left subtree.
// Alg. 3 never puts the lowest leaf of s into p, so mirror images are skipped. The paper leaves Ci·A(s) out
// of the inner loop and adds it at the end; here the inner loop evaluates Eq. 2's internal case in full,
// (Ci·A(s) + c_opt[p]) + c_opt[s∖p], in the order a refit of the new nodes uses (sah.hpp). In float
// arithmetic the two can round differently; this way c_opt[s] is exactly the C(n) the rebuilt nodes will
// store and the float minimum over all trees (rounding is monotone), for one more add per partition.
//
// Ties: among partitions of equal cost the numerically lowest p wins (the first one Alg. 3 meets), in
// every form. Areas never come out as −0 (in Aabb::half_area the three products cannot all be −0), so the
// order in which subset boxes are united changes no cost.
#pragma once

#include <cstdint>

#include "trbvh/core/aabb.hpp"
#include "trbvh/core/sah.hpp"
#include "trbvh/core/schedule.hpp"
#include "trbvh/core/warp.hpp"

namespace trbvh {

/// Lanes whose subsets step 1 of the warp DP groups by their highest bits (optimize_treelet_dp).
constexpr int kTreeletGroupBits = 5;

/// Where the warp DP keeps the box of subset s of an n-leaf treelet: s with its n − 5 low bits rotated
/// above the 5 high ones, so that the 32 lanes of step 1, each holding one value of the high bits, write
/// 32 consecutive words at a time.
TRBVH_HD std::uint32_t subset_box_slot(std::uint32_t s, int n) {
    const int low_bits = n > kTreeletGroupBits ? n - kTreeletGroupBits : 0;
    return ((s & ((1u << low_bits) - 1u)) << kTreeletGroupBits) | (s >> low_bits);
}

/// The DP's arrays for treelets of up to `Leaves` leaves, indexed by subset (§4.4): on the GPU the warp's
/// shared memory, sized by the kernel's treelet size so that more warps fit on an SM; on the CPU a local.
template <int Leaves>
struct TreeletScratchFor {
    float cost[1 << Leaves];              ///< A(s) until s is optimized, then c_opt[s] (§4.4)
    std::int32_t count[1 << Leaves];      ///< N(s), references under the leaves of s
    std::uint8_t partition[1 << Leaves];  ///< p_opt[s]
    /// The warp form's subset boxes, one array per coordinate, at subset_box_slot(s): step 1 unites them
    /// in leaf order, as a refit would, and the reconstruction writes them to the treelet's nodes.
    float box[6][1 << Leaves];

    TRBVH_HD void store_box(std::uint32_t slot, const Aabb& b) {
        box[0][slot] = b.lo.x;
        box[1][slot] = b.lo.y;
        box[2][slot] = b.lo.z;
        box[3][slot] = b.hi.x;
        box[4][slot] = b.hi.y;
        box[5][slot] = b.hi.z;
    }
    TRBVH_HD Aabb box_at(std::uint32_t slot) const {
        return {{box[0][slot], box[1][slot], box[2][slot]}, {box[3][slot], box[4][slot], box[5][slot]}};
    }

    // The DP's results as reconstruction reads them (treelet_reconstruction.hpp).
    TRBVH_HD std::uint32_t partition_of(std::uint32_t s) const { return partition[s]; }
    TRBVH_HD float cost_of(std::uint32_t s) const { return cost[s]; }
    TRBVH_HD std::int32_t count_of(std::uint32_t s) const { return count[s]; }
};

using TreeletScratch = TreeletScratchFor<kMaxTreeletLeaves>;

constexpr float kTreeletInfinity = __builtin_huge_valf();

/// Alg. 3's first partition of s: the lowest leaf of δ = s without its lowest leaf.
TRBVH_HD std::uint32_t first_partition(std::uint32_t s) {
    const std::uint32_t delta = (s - 1) & s;
    return (0u - delta) & s;
}

/// Eq. 2 for subset s given the cost of its best internal node: the collapse into one leaf wins ties, as
/// in subtree_cost(). Stores c_opt[s] over A(s) and p_opt[s].
template <class Scratch>
TRBVH_HD void finish_subset(Scratch& sc, const SahParams& sah, std::uint32_t s, float internal,
                            std::uint32_t p) {
    const float leaf = collapsed_cost(sah, sc.cost[s], sc.count[s]);
    sc.cost[s] = leaf <= internal ? leaf : internal;
    sc.partition[s] = static_cast<std::uint8_t>(p);
}

/// Keeps candidate p of cost c if it is strictly cheaper than the best so far (the lowest p on ties, as
/// candidates come in increasing order).
TRBVH_HD void keep_if_cheaper(float c, std::uint32_t p, float& best, std::uint32_t& best_p) {
    if (c < best) {
        best = c;
        best_p = p;
    }
}

/// Partitions p and its successor q = (p − δ) & s of Alg. 3's enumeration: both costs are read before either is
/// compared, so that a warp waits on one round of shared-memory reads for two candidates (a lone warp near the
/// root waits on every one); the comparisons keep their order, so the pick is that of one at a time. Returns
/// the partition after q.
template <class CostOf>
TRBVH_HD std::uint32_t consider_two_partitions(const SahParams& sah, std::uint32_t s, std::uint32_t delta, float area,
                                               CostOf c_opt, std::uint32_t p, float& best, std::uint32_t& best_p) {
    const std::uint32_t q = (p - delta) & s;
    const float cp = unsaturated_internal_cost(sah, area, c_opt(p), c_opt(s ^ p));
    const float cq = unsaturated_internal_cost(sah, area, c_opt(q), c_opt(s ^ q));
    keep_if_cheaper(cp, p, best, best_p);
    keep_if_cheaper(cq, q, best, best_p);
    return (q - delta) & s;
}

/// Lines 14–17 of Alg. 2 with Alg. 3's enumeration: the partition p of s whose internal node costs least,
/// the lowest p on ties, and that cost in `best`. c_opt(p) reads the optimal cost of subset p.
/// The running minimum starts at the saturation bound with the first partition, and each cost is compared
/// before its saturation: a float is either at most that bound or +inf (or NaN), so while best is at most
/// the bound, c < best exactly when saturated_cost(c) < best, and an update only ever stores a finite c.
/// The pick and the cost are those of comparing saturated costs from +inf, without the saturation in the loop.
/// After the first partition the 2^|δ| − 2 others come two at a time (consider_two_partitions).
template <class CostOf>
TRBVH_HD std::uint32_t best_partition(const SahParams& sah, std::uint32_t s, float area, CostOf c_opt, float& best) {
    const std::uint32_t delta = (s - 1) & s;
    std::uint32_t p = (0u - delta) & s;
    std::uint32_t best_p = p;
    best = kMaxSubtreeCost;
    keep_if_cheaper(unsaturated_internal_cost(sah, area, c_opt(p), c_opt(s ^ p)), p, best, best_p);
    for (p = (p - delta) & s; p != 0;) p = consider_two_partitions(sah, s, delta, area, c_opt, p, best, best_p);
    return best_p;
}

/// The partition best_partition() returns, found again from its cost `best` alone: the first p whose
/// internal node costs exactly `best`. That is the p best_partition() keeps (it replaces its pick only on a
/// strictly lower cost), and when `best` is infinite it keeps the first partition, as here. Lets a DP that
/// keeps only costs (cpu/treelet_batch_dp.hpp) recover p_opt for the few subsets a reconstruction needs.
template <class CostOf>
TRBVH_HD std::uint32_t partition_of_cost(const SahParams& sah, std::uint32_t s, float area, CostOf c_opt,
                                         float best) {
    const std::uint32_t delta = (s - 1) & s;
    const std::uint32_t first = (0u - delta) & s;
    if (!(best < kTreeletInfinity)) return first;
    std::uint32_t p = first;
    do {
        if (internal_cost(sah, area, c_opt(p), c_opt(s ^ p)) == best) return p;
        p = (p - delta) & s;
    } while (p != 0);
    return first;
}

/// Lines 13–21 of Alg. 2 for one subset.
template <class Scratch>
TRBVH_HD void optimize_subset(Scratch& sc, const SahParams& sah, std::uint32_t s) {
    float best;
    const std::uint32_t p = best_partition(sah, s, sc.cost[s], [&](std::uint32_t t) { return sc.cost[t]; }, best);
    finish_subset(sc, sah, s, best, p);
}

/// One lane's share of the partitions of s: p = deposit_bits(x, δ) for x in [x_begin, x_end), the first of
/// them `first` (from the schedule), each next by Alg. 3's step. x = 0 gives p = 0, no partition: the empty
/// set's cost is +inf (step 2 of the warp DP sets it), so that candidate never wins and needs no test.
/// Returns the lowest-p minimum of Eq. 2's internal case in `best`/`best_p`, saturated as in
/// best_partition(). They start at (saturation bound, first partition), so that a lane without a candidate
/// below the bound holds what the lowest lane of all holds when no candidate is: the reductions below then
/// pick the first partition at the bound, as best_partition() does.
template <class Scratch>
TRBVH_HD void best_partition_in_range(const Scratch& sc, const SahParams& sah, std::uint32_t s,
                                      std::uint32_t first, std::uint32_t x_begin, std::uint32_t x_end,
                                      float& best, std::uint32_t& best_p) {
    const std::uint32_t delta = (s - 1) & s;
    const float area = sc.cost[s];
    best = kMaxSubtreeCost;
    best_p = first_partition(s);
    const auto c_opt = [&](std::uint32_t t) { return sc.cost[t]; };
    std::uint32_t p = first;
    std::uint32_t x = x_begin;
    for (; x + 1 < x_end; x += 2) p = consider_two_partitions(sah, s, delta, area, c_opt, p, best, best_p);
    if (x < x_end) keep_if_cheaper(unsaturated_internal_cost(sah, area, c_opt(p), c_opt(s ^ p)), p, best, best_p);
}

/// The DP on one thread. Leaves' boxes, costs C(L_i) and counts N(L_i) in arrays of n (2 … 8).
/// Subsets are visited in increasing bitmask order, which puts every subset after all of its own.
/// Returns c_opt of the full set; `sc` holds c_opt and p_opt of every subset of two or more leaves.
TRBVH_HD float optimize_treelet_dp(const Aabb* box, const float* cost, const std::int32_t* count, int n,
                                   const SahParams& sah, TreeletScratch& sc) {
    const std::uint32_t full = (1u << n) - 1u;
    Aabb subset_box[1 << kMaxTreeletLeaves];
    sc.count[0] = 0;
    for (std::uint32_t s = 1; s <= full; ++s) {
        const std::uint32_t low = s & (0u - s);
        const int i = lowest_lane(low);
        if (s == low) {
            subset_box[s] = box[i];
            sc.cost[s] = cost[i];
        } else {
            subset_box[s] = merge(subset_box[s ^ low], box[i]);
            sc.cost[s] = subset_box[s].half_area();
        }
        sc.count[s] = sc.count[s ^ low] + count[i];
    }
    for (std::uint32_t s = 3; s <= full; ++s)
        if ((s & (s - 1)) != 0) optimize_subset(sc, sah, s);
    return sc.cost[full];
}

/// The DP on a warp (§4.5). Lane i < n holds leaf i's box, cost and count.
///  1. A(s), N(s) and the box of every subset: lane l takes the 2^(n−5) subsets whose 5 highest bits equal
///     l, uniting the leaves of those high bits once, then for each combination of the remaining low leaves
///     those low leaves and then the high ones' box, so that every box is united in leaf order.
///  2. c_opt of single leaves, and +inf for the empty set (see best_partition_in_range).
///  3. Sizes 2 … n−2 by the pre-generated schedule, one subset per lane and round.
///  4. Size n−1: n subsets, 4 lanes each, every lane a quarter of the partitions, then a min-reduction.
///  5. Size n: all 32 lanes over the partitions of the full set, then a min-reduction.
///  Each lane's share of 4 and 5 starts at the partition the schedule holds for it (make_partition_shares).
/// Reductions pick the lowest lane holding the minimum; lanes hold increasing ranges of p, so this is the
/// lowest minimal p, as in the one-thread form.
template <class Warp, class Scratch>
TRBVH_HD float optimize_treelet_dp(Warp& w, const typename Warp::template Lanes<Aabb>& box,
                                   const typename Warp::template Lanes<float>& cost,
                                   const typename Warp::template Lanes<std::int32_t>& count, int n,
                                   const SubsetSchedule& schedule, const SahParams& sah, Scratch& sc) {
    using FloatLanes = typename Warp::template Lanes<float>;
    using BoolLanes = typename Warp::template Lanes<bool>;
    constexpr int kGroupBits = kTreeletGroupBits;
    const std::uint32_t full = (1u << n) - 1u;

    // 1. Areas and counts, grouped by the 5 highest bits of s.
    const int low_bits = n > kGroupBits ? n - kGroupBits : 0;
    typename Warp::template Lanes<Aabb> high_box;
    typename Warp::template Lanes<std::int32_t> high_count;
    w.for_each_lane([&](int lane) {
        high_box[lane] = Aabb::empty();
        high_count[lane] = 0;
    });
    for (int i = low_bits; i < n; ++i) {
        const Aabb b = w.broadcast(box, i);
        const std::int32_t c = w.broadcast(count, i);
        w.for_each_lane([&](int lane) {
            if ((lane >> (i - low_bits)) & 1) {
                high_box[lane].grow(b);
                high_count[lane] += c;
            }
        });
    }
    Aabb low_box[kMaxTreeletLeaves];
    std::int32_t low_count[kMaxTreeletLeaves];
    for (int i = 0; i < low_bits; ++i) {
        low_box[i] = w.broadcast(box, i);
        low_count[i] = w.broadcast(count, i);
    }
    w.for_each_lane([&](int lane) {
        if ((static_cast<std::uint32_t>(lane) << low_bits) > full) return;
        for (std::uint32_t low = 0; low < (1u << low_bits); ++low) {
            const std::uint32_t s = (static_cast<std::uint32_t>(lane) << low_bits) | low;
            if ((s & (s - 1)) == 0) continue;  // empty set and single leaves
            // Low leaves first: a min or max that ties (+0 against −0) keeps the later leaf's value, both
            // here and in a refit that unites the leaves one by one in order, so the boxes agree bit for bit.
            Aabb b = Aabb::empty();
            std::int32_t c = high_count[lane];
            for (int i = 0; i < low_bits; ++i)
                if ((low >> i) & 1) {
                    b.grow(low_box[i]);
                    c += low_count[i];
                }
            b.grow(high_box[lane]);
            sc.store_box(subset_box_slot(s, n), b);  // (low << 5) | lane: the lanes write consecutive words
            sc.cost[s] = b.half_area();
            sc.count[s] = c;
        }
    });
    // 2. Single leaves, and the empty set, which no partition may leave as one side.
    w.for_each_lane([&](int lane) {
        if (lane < n) {
            sc.cost[1u << lane] = cost[lane];
            sc.count[1u << lane] = count[lane];
        }
        if (lane == 0) sc.cost[0] = kTreeletInfinity;
    });
    w.sync();

    // 3. Sizes 2 … n−2.
    for (int r = 0; r < schedule.num_rounds; ++r) {
        w.for_each_lane([&](int lane) {
            const std::uint32_t s = schedule.subset[r][lane];
            if (s != 0) optimize_subset(sc, sah, s);
        });
        w.sync();
    }

    FloatLanes best;
    typename Warp::template Lanes<std::uint32_t> best_p;
    BoolLanes holds_min;

    // 4. Size n−1: the subset without leaf g goes to lanes 4g … 4g+3.
    if (n - 1 >= 2) {
        w.for_each_lane([&](int lane) {
            const int g = lane / 4;
            best[lane] = kTreeletInfinity;
            best_p[lane] = 0;
            if (g < n) {
                const PartitionShare x = partition_share(1u << (n - 2), 4, static_cast<std::uint32_t>(lane % 4));
                best_partition_in_range(sc, sah, full ^ (1u << g), schedule.first_partition_n_minus_1[lane],
                                        x.begin, x.end, best[lane], best_p[lane]);
            }
        });
        const FloatLanes group_min = w.reduce_min(best, 4);
        w.for_each_lane([&](int lane) { holds_min[lane] = lane / 4 < n && best[lane] == group_min[lane]; });
        const std::uint32_t votes = w.ballot(holds_min);
        w.sync();  // the group's reads of its subset's area come before one lane overwrites it with the cost
        w.for_each_lane([&](int lane) {
            const int g = lane / 4;
            if (g < n && lane == 4 * g + lowest_lane((votes >> (4 * g)) & 0xfu))
                finish_subset(sc, sah, full ^ (1u << g), best[lane], best_p[lane]);
        });
        w.sync();
    }

    // 5. Size n: the full set over all lanes.
    static_assert(Warp::kWidth == kWarpWidth, "the schedule's partition shares are for 32 lanes");
    w.for_each_lane([&](int lane) {
        const PartitionShare x = partition_share(1u << (n - 1), kWarpWidth, static_cast<std::uint32_t>(lane));
        best_partition_in_range(sc, sah, full, schedule.first_partition_n[lane], x.begin, x.end, best[lane],
                                best_p[lane]);
    });
    const FloatLanes all_min = w.reduce_min(best, Warp::kWidth);
    w.for_each_lane([&](int lane) { holds_min[lane] = best[lane] == all_min[lane]; });
    const int winner = lowest_lane(w.ballot(holds_min));
    const std::uint32_t p = w.broadcast(best_p, winner);
    const float internal = w.broadcast(best, winner);
    const float leaf = collapsed_cost(sah, sc.cost[full], sc.count[full]);
    const float c_root = leaf <= internal ? leaf : internal;
    w.sync();
    w.for_each_lane([&](int lane) {
        if (lane == 0) {
            sc.cost[full] = c_root;
            sc.partition[full] = static_cast<std::uint8_t>(p);
        }
    });
    w.sync();
    return c_root;
}

}  // namespace trbvh
