// Stage 2: a parallel, stable radix sort of 64-bit keys with 32-bit values: one MSD pass over the top 12
// varying bits scatters the keys into up to 4096 buckets, then each bucket, most of them small enough for
// the cache, is sorted on its own: LSD passes of 8 bits over its top 16 varying bits, then each run of keys
// still equal, short ones by insertion and long ones the same way again over the bits below. Two passes over
// the whole array instead of one per 12 bits (5 for 60-bit Morton codes), and about two per bucket.
//
// Hand-written because no library serves here: the C++ standard library has no radix sort and its
// parallel algorithms need TBB with libstdc++; CUB (which the CUDA backend uses) runs only on the GPU.
// Stability and a fixed chunking make the result independent of the thread count.
#pragma once

#include <cstdint>
#include <vector>

#include "trbvh/no_init_vector.hpp"

namespace trbvh::cpu {

/// Sorts keys ascending, permuting values alongside, over the low `key_bits` bits (the bits above go along
/// with their keys but are not compared). Equal keys keep their input order.
void radix_sort_pairs(NoInitVector<std::uint64_t>& keys, NoInitVector<std::int32_t>& values, int key_bits,
                      int threads);

}  // namespace trbvh::cpu
