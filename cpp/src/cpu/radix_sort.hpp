// Stage 2: a parallel, stable LSD radix sort of 64-bit keys with 32-bit values.
//
// Hand-written because no library serves here: the C++ standard library has no radix sort and its
// parallel algorithms need TBB with libstdc++; CUB (which the CUDA backend uses) runs only on the GPU.
// Stability and a fixed chunking make the result independent of the thread count.
#pragma once

#include <cstdint>
#include <vector>

#include "trbvh/no_init_vector.hpp"

namespace trbvh::cpu {

/// Sorts keys ascending, permuting values alongside, over the low `key_bits` bits. Equal keys keep
/// their input order. Digits of up to 12 bits, as few passes as key_bits allows; a pass whose digit is
/// the same in every key is skipped.
void radix_sort_pairs(NoInitVector<std::uint64_t>& keys, NoInitVector<std::int32_t>& values, int key_bits,
                      int threads);

}  // namespace trbvh::cpu
