#include "cpu/treelet_batch_dp.hpp"

// With GCC on x86-64 the batch DP is also compiled for x86-64-v4 (AVX-512: the 16 lanes in one register)
// and x86-64-v3 (AVX2), and the loader picks the clone the CPU runs; the arithmetic is the same IEEE single
// precision in each (-ffp-contract=off keeps FMA out), so the results do not depend on the clone.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__ELF__)
#define TRBVH_SIMD_CLONES __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define TRBVH_SIMD_CLONES
#endif

#if defined(__GNUC__)
#define TRBVH_INLINE inline __attribute__((always_inline))
#else
#define TRBVH_INLINE inline
#endif

namespace trbvh::cpu {

namespace {

constexpr int L = kTreeletBatch;

struct LaneBoxes {
    float lo[3][L], hi[3][L];
    std::int32_t count[L];
};

/// A(s) and N(s) of every subset, depth first over the leaves so that only one box per level is kept:
/// the subsets in the lexicographic order of their leaf lists, each grown from its prefix by one leaf.
/// Boxes are united exactly (min/max), so the order of uniting changes no area (core/treelet_dp.hpp).
TRBVH_INLINE void subset_areas(TreeletBatch& b, int n) {
    LaneBoxes box[kMaxTreeletLeaves + 1];
    std::uint32_t subset[kMaxTreeletLeaves + 1];
    int leaf[kMaxTreeletLeaves + 1];
    for (int l = 0; l < L; ++l) {
        for (int a = 0; a < 3; ++a) {
            box[0].lo[a][l] = Aabb::empty().lo.x;
            box[0].hi[a][l] = Aabb::empty().hi.x;
        }
        box[0].count[l] = 0;
    }
    subset[0] = 0;
    int depth = 1;
    leaf[1] = 0;
    while (depth > 0) {
        const int i = leaf[depth];
        const std::uint32_t s = subset[depth - 1] | (1u << i);
        subset[depth] = s;
        const LaneBoxes& prefix = box[depth - 1];
        LaneBoxes& grown = box[depth];
        for (int a = 0; a < 3; ++a) {
#pragma omp simd
            for (int l = 0; l < L; ++l) {
                grown.lo[a][l] = fmin_hd(prefix.lo[a][l], b.lo[a][i][l]);
                grown.hi[a][l] = fmax_hd(prefix.hi[a][l], b.hi[a][i][l]);
            }
        }
        const bool single = depth == 1;
#pragma omp simd
        for (int l = 0; l < L; ++l) {
            // Aabb::half_area() of a non-empty box, term by term.
            const float dx = grown.hi[0][l] - grown.lo[0][l];
            const float dy = grown.hi[1][l] - grown.lo[1][l];
            const float dz = grown.hi[2][l] - grown.lo[2][l];
            const float xy = dx * dy, yz = dy * dz, zx = dz * dx;
            grown.count[l] = prefix.count[l] + b.leaf_count[i][l];
            b.area[s][l] = (xy + yz) + zx;
            b.count[s][l] = grown.count[l];
            b.cost[s][l] = single ? b.leaf_cost[i][l] : 0.0f;
        }
        if (i + 1 < n) {
            leaf[depth + 1] = i + 1;
            ++depth;
        } else if (--depth > 0) {
            ++leaf[depth];
        }
    }
}

/// The running minimum of `c` over the partitions of one chain: keeps the earlier of equal costs, as the
/// one-thread form's strict comparison does. With Track, also the partition of the minimum, which needs each
/// cost saturated (saturated ties keep the earlier partition); without, the caller saturates the minimum
/// once (sah.hpp: the same value).
template <bool Track>
TRBVH_INLINE void min_over_partitions(const float* area, const float* left, const float* right, const SahParams& sah,
                                      std::int32_t p, float* best, std::int32_t* best_p) {
#pragma omp simd
    for (int l = 0; l < L; ++l) {
        const float c = Track ? internal_cost(sah, area[l], left[l], right[l])
                              : unsaturated_internal_cost(sah, area[l], left[l], right[l]);
        if (Track) {
            const std::int32_t better = -static_cast<std::int32_t>(c < best[l]);
            best_p[l] = (best_p[l] & ~better) | (p & better);
        }
        best[l] = c < best[l] ? c : best[l];
    }
}

/// Lines 13–21 of Alg. 2 for subset s in every lane: c_opt[s] over all partitions (Alg. 3), each cost
/// being Eq. 2's internal case in full as in core/treelet_dp.hpp. The partitions run as two interleaved
/// chains, without and with the highest leaf t of δ, which halves the dependency chain of the minimum.
/// With Track (for the full set, whose partition every rewrite needs and whose scan is the longest) the
/// best partition is kept too, the lowest p of equal costs as in the one-thread form.
template <bool Track>
TRBVH_INLINE void optimize_subset_batch(TreeletBatch& b, const SahParams& sah, std::uint32_t s) {
    const std::uint32_t delta = (s - 1) & s;
    const std::uint32_t t = 1u << (31 - __builtin_clz(delta));
    const std::uint32_t rest = delta ^ t;
    const std::int32_t first = static_cast<std::int32_t>(first_partition(s));
    const float* area = b.area[s];
    float best0[L], best1[L];
    std::int32_t p0[L], p1[L];
#pragma omp simd
    for (int l = 0; l < L; ++l) {
        best0[l] = best1[l] = kTreeletInfinity;
        p0[l] = p1[l] = first;
    }
    std::uint32_t q = 0;
    do {
        const std::uint32_t q1 = q | t;
        min_over_partitions<Track>(area, b.cost[q1], b.cost[s ^ q1], sah, static_cast<std::int32_t>(q1), best1, p1);
        if (q != 0)
            min_over_partitions<Track>(area, b.cost[q], b.cost[s ^ q], sah, static_cast<std::int32_t>(q), best0, p0);
        q = (q - rest) & rest;
    } while (q != 0);
#pragma omp simd
    for (int l = 0; l < L; ++l) {
        const float internal = saturated_cost(best1[l] < best0[l] ? best1[l] : best0[l]);
        const float leaf = collapsed_cost(sah, area[l], b.count[s][l]);
        b.internal[s][l] = internal;
        b.cost[s][l] = leaf <= internal ? leaf : internal;
        if (Track) {
            const bool take1 = best1[l] < best0[l] || (best1[l] == best0[l] && p1[l] < p0[l]);
            b.root_partition[l] = take1 ? p1[l] : p0[l];
        }
    }
}

}  // namespace

TRBVH_SIMD_CLONES void optimize_treelet_batch(TreeletBatch& batch, int n, const SahParams& sah) {
    subset_areas(batch, n);
    const std::uint32_t full = (1u << n) - 1u;
    for (std::uint32_t s = 3; s < full; ++s)
        if ((s & (s - 1)) != 0) optimize_subset_batch<false>(batch, sah, s);
    optimize_subset_batch<true>(batch, sah, full);
    batch.full = full;
}

}  // namespace trbvh::cpu
