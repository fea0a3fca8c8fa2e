#include "cpu/presplit.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "cpu/chunked_prefix_sum.hpp"
#include "cpu/morton_codes.hpp"
#include "cpu/parallel.hpp"
#include "trbvh/core/split.hpp"

namespace trbvh::cpu {

namespace {

/// Pre-splitting may not make more references than the intermediate tree's int32 node ids can number.
constexpr std::int64_t kMaxReferences = std::int64_t{1} << 30;

struct Triangle {
    Vec3 a, b, c;
};

Triangle triangle_of(const MeshView& mesh, std::int32_t f) {
    return {mesh.vertex(mesh.index(f, 0)), mesh.vertex(mesh.index(f, 1)), mesh.vertex(mesh.index(f, 2))};
}

/// Σ min(⌊D·p_t⌋, s_max + 1), one of §5.1's parallel reductions; an integer sum, the same in any order.
std::int64_t total_splits(const NoInitVector<float>& priority, double d, std::int64_t s_max, int threads) {
    const std::int64_t m = static_cast<std::int64_t>(priority.size());
    std::int64_t sum = 0;
#pragma omp parallel for num_threads(threads) schedule(static) reduction(+ : sum)
    for (std::int64_t t = 0; t < m; ++t) sum += split_count(d, priority[t], s_max + 1);
    return sum;
}

/// Σp_t from the fixed-point terms of split.hpp: an upper bound, the same at any thread count.
double priority_sum(const NoInitVector<float>& priority, int e_max, int threads) {
    const std::int64_t m = static_cast<std::int64_t>(priority.size());
    std::uint64_t sum = 0;
#pragma omp parallel for num_threads(threads) schedule(static) reduction(+ : sum)
    for (std::int64_t t = 0; t < m; ++t) sum += priority_fixed_point(priority[t], e_max);
    return std::ldexp(static_cast<double>(sum), e_max - 32);
}

}  // namespace

double split_scale(const NoInitVector<float>& priority, std::int64_t s_max, int threads) {
    const std::int64_t m = static_cast<std::int64_t>(priority.size());
    float p_max = 0.0f;
#pragma omp parallel for num_threads(threads) schedule(static) reduction(max : p_max)
    for (std::int64_t t = 0; t < m; ++t) p_max = fmax_hd(p_max, priority[t]);
    if (s_max <= 0 || !(p_max > 0.0f)) return 0.0;
    int e_max;
    std::frexp(p_max, &e_max);

    // Eq. 3. Σp_t is bounded from above, so Σ⌊D_min·p_t⌋ <= s_max; halving guards the last ulp.
    double lo = static_cast<double>(s_max) / priority_sum(priority, e_max, threads);
    std::int64_t count_lo = total_splits(priority, lo, s_max, threads);
    while (count_lo > s_max) {
        lo *= 0.5;
        count_lo = total_splits(priority, lo, s_max, threads);
    }
    // Eq. 4; when D_min gives no split at all, the D at which the top priority alone exceeds s_max.
    double hi = count_lo > 0 ? lo * static_cast<double>(s_max) / static_cast<double>(count_lo)
                             : static_cast<double>(s_max + 1) / static_cast<double>(p_max);

    constexpr int kPaperRounds = 6;
    constexpr int kMaxRounds = 64;
    const std::int64_t target = s_max - s_max / 100;
    bool hi_exceeds = false;  // whether Σ⌊hi·p_t⌋ > s_max is known
    for (int round = 0; round < kMaxRounds && count_lo < s_max; ++round) {
        if (round >= kPaperRounds) {
            if (count_lo >= target) break;
            if (!hi_exceeds) {
                const std::int64_t count_hi = total_splits(priority, hi, s_max, threads);
                if (count_hi <= s_max) {  // Eq. 4 fell short: the bound itself is feasible
                    lo = hi;
                    count_lo = count_hi;
                    hi *= 2.0;
                    continue;
                }
                hi_exceeds = true;
            }
        }
        const double mid = 0.5 * (lo + hi);
        if (!(lo < mid && mid < hi)) break;
        const std::int64_t count = total_splits(priority, mid, s_max, threads);
        if (count > s_max) {
            hi = mid;
            hi_exceeds = true;
        } else {
            lo = mid;
            count_lo = count;
        }
    }
    return lo;
}

References presplit(const MeshView& mesh, const References& triangles, float beta, int threads) {
    const std::int64_t m = static_cast<std::int64_t>(triangles.size());
    const double budget = std::floor(static_cast<double>(beta) * static_cast<double>(m));
    if (!(budget < static_cast<double>(kMaxReferences - m)))
        throw std::invalid_argument("split_budget: " + std::to_string(beta) + " would allow more than 2^30 references for " +
                                    std::to_string(m) + " triangles");
    const std::int64_t s_max = static_cast<std::int64_t>(budget);
    if (s_max <= 0) return triangles;

    // §5.2: the priorities over the grid the LBVH of the unsplit triangles would use.
    const Aabb grid_bounds = morton_grid_bounds(triangles, threads);
    const MortonGrid grid = morton_grid(grid_bounds);
    NoInitVector<float> priority(static_cast<std::size_t>(m));
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::int64_t t = 0; t < m; ++t) {
        const Triangle tri = triangle_of(mesh, triangles.prim[t]);
        priority[t] = split_priority(grid, tri.a, tri.b, tri.c);
    }
    const double d = split_scale(priority, s_max, threads);
    if (!(d > 0.0)) return triangles;

    // s_t + 1 slots per triangle, laid out by a prefix sum: positions depend on the input alone.
    NoInitVector<std::int64_t> offset(static_cast<std::size_t>(m) + 1);
    ChunkedPrefixSum prefix(m, threads);
    const auto slot_count = [&](std::int64_t t) { return 1 + split_count(d, priority[t], s_max + 1); };
    const std::int64_t slots = prefix.sum(slot_count);
    prefix.each(slot_count, [&](std::int64_t t, std::int64_t before) { offset[t] = before; });
    offset[m] = slots;

    // §5.1: the split tasks of each triangle, depth first, the piece below each plane first.
    References out;
    out.box.resize(static_cast<std::size_t>(slots));
    out.prim.resize(static_cast<std::size_t>(slots));
    out.morton_bounds = grid_bounds;
    NoInitVector<std::int64_t> emitted(static_cast<std::size_t>(m));
    bool short_of_slots = false;
#pragma omp parallel num_threads(threads) reduction(|| : short_of_slots)
    {
        std::vector<SplitTask> stack;
#pragma omp for schedule(dynamic, 1024)
        for (std::int64_t t = 0; t < m; ++t) {
            std::int64_t pos = offset[t];
            const std::int32_t prim = triangles.prim[t];
            const std::int32_t splits = static_cast<std::int32_t>(offset[t + 1] - offset[t] - 1);
            if (splits == 0) {
                out.box[pos] = triangles.box[t];
                out.prim[pos] = prim;
                emitted[t] = 1;
                continue;
            }
            const Triangle tri = triangle_of(mesh, prim);
            stack.assign(1, SplitTask{triangles.box[t], prim, splits});
            while (!stack.empty()) {
                const SplitTask task = stack.back();
                stack.pop_back();
                SplitTask first, second;
                if (task.splits > 0 && split_task(grid, tri.a, tri.b, tri.c, task, first, second)) {
                    stack.push_back(second);
                    stack.push_back(first);
                    continue;
                }
                out.box[pos] = task.box;
                out.prim[pos] = task.prim;
                ++pos;
            }
            emitted[t] = pos - offset[t];
            short_of_slots = short_of_slots || pos < offset[t + 1];
        }
    }
    if (!short_of_slots) return out;

    // Pieces too thin to cut left slots unused: close the gaps, keeping the order.
    NoInitVector<std::int64_t> packed(static_cast<std::size_t>(m) + 1);
    packed[0] = 0;
    for (std::int64_t t = 0; t < m; ++t) packed[t + 1] = packed[t] + emitted[t];
    References dense;
    dense.box.resize(static_cast<std::size_t>(packed[m]));
    dense.prim.resize(static_cast<std::size_t>(packed[m]));
    dense.morton_bounds = grid_bounds;
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::int64_t t = 0; t < m; ++t) {
        for (std::int64_t k = 0; k < emitted[t]; ++k) {
            dense.box[packed[t] + k] = out.box[offset[t] + k];
            dense.prim[packed[t] + k] = out.prim[offset[t] + k];
        }
    }
    return dense;
}

}  // namespace trbvh::cpu
