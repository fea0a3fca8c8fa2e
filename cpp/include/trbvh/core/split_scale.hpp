// The scale factor D of triangle pre-splitting (paper §5.1: Eq. 3, Eq. 4, then bisection), written once for
// every backend. The search needs only sums over the triangles' priorities, which a backend takes in parallel;
// each sum is an integer (the fixed-point Σp_t of split.hpp, Σ min(⌊D·p_t⌋, s_max + 1)), exact in any order,
// so every step takes the same branch on every backend and thread count, and D comes out the same, bit for bit.
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "trbvh/core/hd.hpp"

namespace trbvh {

/// Rounds of bisection the paper finds enough (§5.1).
constexpr int kSplitBisectionRounds = 6;
/// Rounds whose candidates split_scale hands to prefetch at a time, unless the backend asks for other blocks: a
/// backend may take their sums in one pass (2^r − 1 of them), which spares it a trip to the host per round but
/// costs it per candidate. On an H100, passes of 7 candidates (two for the paper's six rounds) instead of one of
/// 63 took the pre-split of 10.5M triangles from 2.98 to 2.71 ms; on dragon's 0.87M, where a pass costs little
/// beside its trip to the host, from 0.400 to 0.407 ms.
constexpr int kSplitPrefetchRounds = 3;

/// Eq. 3: D_min = s_max / Σp_t.
TRBVH_HD double eq3_d_min(std::int64_t s_max, double priority_sum) {
    return static_cast<double>(s_max) / priority_sum;
}

/// Entry k of the values `rounds` rounds of bisection from [lo, hi] can try, as a complete binary tree in
/// breadth-first order: entry k's interval is split at its midpoint, entry 2k + 1 takes the lower half (the
/// midpoint gave too many splits), entry 2k + 2 the upper one. Walks down from [lo, hi] to entry k and puts
/// its midpoint in `value`; false when a midpoint on the way, its own included, does not fall strictly inside
/// its interval, where the bisection stops (`value` is then a value of D that the bisection never tries).
TRBVH_HD bool bisection_candidate(double lo, double hi, std::uint32_t k, double& value) {
    const std::uint32_t node = k + 1;  // 1-based: the bits below the leading one lead from the root, 1 = upper
    bool inside = true;
    for (int level = 30 - clz32(node);; --level) {
        const double mid = 0.5 * (lo + hi);
        inside = inside && lo < mid && mid < hi;
        if (level < 0) {
            value = mid;
            return inside;
        }
        if ((node >> level) & 1u)
            lo = mid;
        else
            hi = mid;
    }
}

/// The values bisection_candidate() gives for the 2^rounds − 1 entries, in order, those the bisection never
/// tries left out.
inline std::vector<double> bisection_candidates(double lo, double hi, int rounds) {
    std::vector<double> out;
    for (std::uint32_t k = 0; k + 1 < (1u << rounds); ++k) {
        double value;
        if (bisection_candidate(lo, hi, k, value)) out.push_back(value);
    }
    return out;
}

/// Eq. 4: D_max = D_min · s_max / Σ⌊D_min·p_t⌋; when D_min gives no split at all, the D at which the top
/// priority alone exceeds s_max.
TRBVH_HD double eq4_d_max(double d_min, std::int64_t count_at_d_min, std::int64_t s_max, float p_max) {
    return count_at_d_min > 0 ? d_min * static_cast<double>(s_max) / static_cast<double>(count_at_d_min)
                              : static_cast<double>(s_max + 1) / static_cast<double>(p_max);
}

/// D and the splits Σ min(⌊D·p_t⌋, s_max + 1) it gives.
struct SplitScale {
    double d;
    std::int64_t splits;
};

/// D for a budget of s_max splits: the largest D found with Σ⌊D·p_t⌋ <= s_max, within 1% of s_max where the
/// priorities allow. `Sums` takes the sums over the priorities p_t:
///   float max_priority();                            the largest p_t
///   double priority_sum(int e_max);                  Σp_t from split.hpp's fixed-point terms (an upper bound)
///   std::int64_t total_splits(double d);             Σ min(⌊d·p_t⌋, s_max + 1)
///   void prefetch(const std::vector<double>& ds);    a hint: total_splits will be asked for some of these
///   int prefetch_rounds();                           rounds of bisection whose candidates go to one prefetch
template <class Sums>
SplitScale split_scale(Sums& sums, std::int64_t s_max) {
    if (s_max <= 0) return {0.0, 0};
    const float p_max = sums.max_priority();
    if (!(p_max > 0.0f)) return {0.0, 0};
    int e_max;
    std::frexp(p_max, &e_max);

    // Eq. 3. Σp_t is bounded from above, so Σ⌊D_min·p_t⌋ <= s_max; halving guards the last ulp.
    double lo = eq3_d_min(s_max, sums.priority_sum(e_max));
    std::int64_t count_lo = sums.total_splits(lo);
    while (count_lo > s_max) {
        lo *= 0.5;
        count_lo = sums.total_splits(lo);
    }
    double hi = eq4_d_max(lo, count_lo, s_max, p_max);

    constexpr int kMaxRounds = 64;
    const std::int64_t target = s_max - s_max / 100;
    bool hi_exceeds = false;  // whether Σ⌊hi·p_t⌋ > s_max is known
    int block_start = -1;     // the round whose candidates were last handed to prefetch
    for (int round = 0; round < kMaxRounds && count_lo < s_max; ++round) {
        if (round >= kSplitBisectionRounds) {
            if (count_lo >= target) break;
            if (!hi_exceeds) {
                const std::int64_t count_hi = sums.total_splits(hi);
                if (count_hi <= s_max) {  // Eq. 4 fell short: the bound itself is feasible
                    lo = hi;
                    count_lo = count_hi;
                    hi *= 2.0;
                    block_start = -1;  // an interval outside the candidates handed on
                    continue;
                }
                hi_exceeds = true;
            }
        }
        if (block_start < 0 || round - block_start >= sums.prefetch_rounds()) {
            block_start = round;
            sums.prefetch(bisection_candidates(lo, hi, sums.prefetch_rounds()));
        }
        const double mid = 0.5 * (lo + hi);
        if (!(lo < mid && mid < hi)) break;
        const std::int64_t count = sums.total_splits(mid);
        if (count > s_max) {
            hi = mid;
            hi_exceeds = true;
        } else {
            lo = mid;
            count_lo = count;
        }
    }
    return {lo, count_lo};
}

}  // namespace trbvh
