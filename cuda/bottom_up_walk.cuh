// The parallel bottom-up traversal of Karras 2012 §4 (used in §3.1 and §4.6 of the paper): one walk per
// leaf towards the root; an atomic counter per internal node stops the first walk to arrive and lets the
// second continue, so a node is visited after its whole subtree and exactly once.
#pragma once

#include <cuda/atomic>

#include <climits>
#include <cstdint>

namespace trbvh::cuda {

/// Counts an arrival at internal node `node`; true for the second one, which goes on to visit it.
/// Every arrival releases its walk's writes; only the second acquires them (a fence after reading the
/// first's count), so the walks that end here pay no acquire.
__device__ __forceinline__ bool second_arrival(std::uint32_t* arrivals, std::int32_t node) {
    ::cuda::atomic_ref<std::uint32_t, ::cuda::thread_scope_device> counter(arrivals[node]);
    if (counter.fetch_add(1u, ::cuda::memory_order_release) == 0u) return false;
    ::cuda::atomic_thread_fence(::cuda::memory_order_acquire, ::cuda::thread_scope_device);
    return true;
}

/// The fit's arrival counter of internal node p is its N(p) entry until the second arrival writes N(p)
/// there. The hierarchy starts it at kSameWarp for a node whose leaves all lie in one aligned block of 32,
/// so that both of its walks run in one warp (thread k walks from leaf k), else at 0.
constexpr std::int32_t kSameWarp = INT32_MIN;

/// An arrival of the fit at a node with counter `counter`; true for the second one. Within one warp the
/// warp's syncs between the walks' steps order their writes, so the count needs no fence there.
__device__ __forceinline__ bool second_fit_arrival(std::int32_t* counter) {
    ::cuda::atomic_ref<std::int32_t, ::cuda::thread_scope_device> c(*counter);
    if (c.load(::cuda::memory_order_relaxed) < 0) return c.fetch_add(1, ::cuda::memory_order_relaxed) != kSameWarp;
    if (c.fetch_add(1, ::cuda::memory_order_release) == 0) return false;
    ::cuda::atomic_thread_fence(::cuda::memory_order_acquire, ::cuda::thread_scope_device);
    return true;
}

}  // namespace trbvh::cuda
