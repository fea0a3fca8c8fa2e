// Stage 2: a parallel, stable LSD radix sort of 64-bit keys with 32-bit values.
//
// Hand-written because no library serves here: the C++ standard library has no radix sort and its
// parallel algorithms need TBB with libstdc++; CUB (which the CUDA backend uses) runs only on the GPU.
// Stability and a fixed chunking make the result independent of the thread count.
#pragma once

#include <cstdint>
#include <vector>

namespace trbvh::cpu {

/// Sorts keys ascending, permuting values alongside, over the low `key_bits` bits. Equal keys keep
/// their input order.
void radix_sort_pairs(std::vector<std::uint64_t>& keys, std::vector<std::int32_t>& values, int key_bits,
                      int threads);

}  // namespace trbvh::cpu
