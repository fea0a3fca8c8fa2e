// The parallel bottom-up traversal of Karras 2012 §4 (used in §3.1 and §4.6 of the paper): one walk per
// leaf towards the root; an atomic counter per internal node stops the first walk to arrive and lets the
// second continue, so a node is visited after its whole subtree and exactly once.
#pragma once

#include <cuda/atomic>

#include <cstdint>

namespace trbvh::cuda {

/// Counts an arrival at internal node `node`; true for the second one, which goes on to visit it.
/// Every arrival is an acquire-release increment: it releases its walk's writes, and the second arrival,
/// which reads the count the first one released, acquires them. One atomic, where a release increment and
/// a separate acquire fence for the second arrival made the second wait on two barriers.
__device__ __forceinline__ bool second_arrival(std::uint32_t* arrivals, std::int32_t node) {
    ::cuda::atomic_ref<std::uint32_t, ::cuda::thread_scope_device> counter(arrivals[node]);
    return counter.fetch_add(1u, ::cuda::memory_order_acq_rel) != 0u;
}

/// The same for a counter in shared memory whose two walks run in one block: the order is the block's only.
__device__ __forceinline__ bool second_arrival_in_block(std::uint32_t* arrivals) {
    ::cuda::atomic_ref<std::uint32_t, ::cuda::thread_scope_block> counter(*arrivals);
    return counter.fetch_add(1u, ::cuda::memory_order_acq_rel) != 0u;
}

}  // namespace trbvh::cuda
