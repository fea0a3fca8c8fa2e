// Host/device qualifiers for the shared core math.
//
// Everything under trbvh/core is written once and compiled both by the host compiler (CPU backend)
// and by nvcc (CUDA backend). For the two backends to produce bit-identical BVHs the core math must
// avoid FMA contraction: the build passes -ffp-contract=off to the host compiler and -fmad=false to nvcc.
#pragma once

#if defined(__CUDACC__)
#define TRBVH_HD __host__ __device__ __forceinline__
#else
#define TRBVH_HD inline
#endif

#include <cstdint>

namespace trbvh {

/// Count of leading zero bits of a 64-bit word (64 for zero).
TRBVH_HD int clz64(std::uint64_t x) {
#if defined(__CUDA_ARCH__)
    return __clzll(static_cast<long long>(x));
#else
    return x == 0 ? 64 : __builtin_clzll(x);
#endif
}

/// Count of leading zero bits of a 32-bit word (32 for zero).
TRBVH_HD int clz32(std::uint32_t x) {
#if defined(__CUDA_ARCH__)
    return __clz(static_cast<int>(x));
#else
    return x == 0 ? 32 : __builtin_clz(x);
#endif
}

/// Number of set bits of a 32-bit word.
TRBVH_HD int popcount32(std::uint32_t x) {
#if defined(__CUDA_ARCH__)
    return __popc(x);
#else
    return __builtin_popcount(x);
#endif
}

TRBVH_HD float fmin_hd(float a, float b) { return a < b ? a : b; }
TRBVH_HD float fmax_hd(float a, float b) { return a > b ? a : b; }

}  // namespace trbvh
