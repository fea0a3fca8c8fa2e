// OpenMP plumbing shared by the CPU stages: the thread count of a build and stage timing.
#pragma once

#include <chrono>
#include <map>
#include <string>

#include "trbvh/config.hpp"

#ifdef _OPENMP
#include <omp.h>
#endif

namespace trbvh::cpu {

/// The number of threads a build runs with: `requested`, or every available one when 0 (OpenMP's count,
/// which OMP_NUM_THREADS sets, held to kMaxThreads). A request above kMaxThreads throws std::invalid_argument.
inline int resolve_threads(int requested) {
    if (requested > kMaxThreads) require_thread_count(requested);  // throws
#ifdef _OPENMP
    if (requested > 0) return requested;
    const int available = omp_get_max_threads();
    return available < kMaxThreads ? available : kMaxThreads;
#else
    (void)requested;
    return 1;
#endif
}

/// Times one stage of a build into a map of milliseconds.
class StageTimer {
public:
    explicit StageTimer(std::map<std::string, double>& out) : out_(out), start_(Clock::now()) {}

    /// Ends the running stage under `name` and starts the next one.
    void lap(const std::string& name) {
        auto now = Clock::now();
        out_[name] += std::chrono::duration<double, std::milli>(now - start_).count();
        start_ = now;
    }

private:
    using Clock = std::chrono::steady_clock;
    std::map<std::string, double>& out_;
    Clock::time_point start_;
};

}  // namespace trbvh::cpu
