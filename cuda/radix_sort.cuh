// Stage 2 on the GPU: CUB's device radix sort (CCCL, shipped with the CUDA toolkit). It is stable, so
// equal Morton codes keep their reference order and the result equals the CPU's radix sort.
#pragma once

#include <cstdint>

#include "device_memory.hpp"

namespace trbvh::cuda {

/// Sorts (keys, values) by the low `key_bits` bits of the keys, ascending, in place. Returns the bytes of
/// the sort's temporaries (the second buffers of the double-buffered passes and CUB's scratch), freed again
/// on return.
std::size_t radix_sort_pairs(DeviceBuffer<std::uint64_t>& keys, DeviceBuffer<std::int32_t>& values, int key_bits);

}  // namespace trbvh::cuda
