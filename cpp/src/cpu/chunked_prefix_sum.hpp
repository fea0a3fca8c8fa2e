// A parallel prefix sum over [0, n) in chunks of a fixed size, so that its result does not depend on the
// thread count: the compactions of the CPU stages (valid triangles, merged leaf references, the trace
// copy's internal nodes) count per chunk, sum over the chunks, then place each element.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

namespace trbvh::cpu {

class ChunkedPrefixSum {
public:
    ChunkedPrefixSum(std::int64_t n, int threads, std::int64_t chunk = std::int64_t{1} << 14)
        : n_(n), chunk_(chunk), threads_(threads), start_(static_cast<std::size_t>((n + chunk - 1) / chunk) + 1, 0) {}

    /// Adds count(i) over each chunk in parallel, then over the chunks; returns the total.
    template <class Count>
    std::int64_t sum(Count count) {
        const std::int64_t chunks = num_chunks();
#pragma omp parallel for num_threads(threads_) schedule(static)
        for (std::int64_t c = 0; c < chunks; ++c) {
            std::int64_t s = 0;
            for (std::int64_t i = c * chunk_; i < end_of(c); ++i) s += count(i);
            start_[c + 1] = s;
        }
        for (std::int64_t c = 0; c < chunks; ++c) start_[c + 1] += start_[c];
        return start_[chunks];
    }

    /// After sum(): calls visit(i, before) for every i, chunks in parallel, where before is the sum of
    /// count(j) over j < i; count must give what it gave to sum().
    template <class Count, class Visit>
    void each(Count count, Visit visit) const {
        const std::int64_t chunks = num_chunks();
#pragma omp parallel for num_threads(threads_) schedule(static)
        for (std::int64_t c = 0; c < chunks; ++c) {
            std::int64_t before = start_[c];
            for (std::int64_t i = c * chunk_; i < end_of(c); ++i) {
                visit(i, before);
                before += count(i);
            }
        }
    }

private:
    std::int64_t num_chunks() const { return static_cast<std::int64_t>(start_.size()) - 1; }
    std::int64_t end_of(std::int64_t c) const { return std::min(n_, (c + 1) * chunk_); }

    std::int64_t n_, chunk_;
    int threads_;
    std::vector<std::int64_t> start_;
};

}  // namespace trbvh::cpu
