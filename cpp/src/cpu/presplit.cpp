#include "cpu/presplit.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "cpu/chunked_prefix_sum.hpp"
#include "cpu/morton_codes.hpp"
#include "cpu/parallel.hpp"
#include "trbvh/core/split.hpp"
#include "trbvh/core/split_scale.hpp"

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

/// §5.1's parallel reductions over the priorities for split_scale (core/split_scale.hpp): integer sums and a
/// maximum, the same at any thread count.
class PrioritySums {
public:
    PrioritySums(const NoInitVector<float>& priority, std::int64_t s_max, int threads)
        : p_(priority), m_(static_cast<std::int64_t>(priority.size())), s_max_(s_max), threads_(threads) {}

    float max_priority() const {
        float p_max = 0.0f;
#pragma omp parallel for num_threads(threads_) schedule(static) reduction(max : p_max)
        for (std::int64_t t = 0; t < m_; ++t) p_max = fmax_hd(p_max, p_[t]);
        return p_max;
    }

    double priority_sum(int e_max) const {
        std::uint64_t sum = 0;
#pragma omp parallel for num_threads(threads_) schedule(static) reduction(+ : sum)
        for (std::int64_t t = 0; t < m_; ++t) sum += priority_fixed_point(p_[t], e_max);
        return priority_sum_of_fixed_point(sum, e_max);
    }

    std::int64_t total_splits(double d) const {
        std::int64_t sum = 0;
#pragma omp parallel for num_threads(threads_) schedule(static) reduction(+ : sum)
        for (std::int64_t t = 0; t < m_; ++t) sum += split_count(d, p_[t], s_max_ + 1);
        return sum;
    }

    /// One pass per sum asked for is cheaper here than many sums in one pass.
    void prefetch(const std::vector<double>&) const {}
    int prefetch_rounds() const { return kSplitPrefetchRounds; }

private:
    const NoInitVector<float>& p_;
    std::int64_t m_, s_max_;
    int threads_;
};

}  // namespace

double split_scale(const NoInitVector<float>& priority, std::int64_t s_max, int threads) {
    PrioritySums sums(priority, s_max, threads);
    return trbvh::split_scale(sums, s_max).d;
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
                if (task.splits > 0 &&
                    split_task_clipping_if_needed(grid, tri.a, tri.b, tri.c, task, first, second)) {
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
