// The hardware warp as the Warp type of core/warp.hpp: a Lanes<T> is one register per thread,
// for_each_lane runs the step once with the thread's own lane, and the collectives are
// __shfl_sync / __shfl_xor_sync / __ballot_sync / __syncwarp over all 32 lanes. The treelet code of
// core/treelet*.hpp compiles against it unchanged; EmulatedWarp is its CPU twin (bit-identical results:
// the same butterfly order in the reductions, the same lowest-lane choices).
#pragma once

#include <cstdint>

#include "trbvh/core/hd.hpp"
#include "trbvh/core/warp.hpp"

namespace trbvh::cuda {

constexpr unsigned kFullMask = 0xffffffffu;

struct CudaWarp {
    static constexpr int kWidth = kWarpWidth;

    template <class T>
    struct Lanes {
        T v;
        __device__ __forceinline__ T& operator[](int) { return v; }
        __device__ __forceinline__ const T& operator[](int) const { return v; }
    };

    __device__ __forceinline__ static int lane() { return static_cast<int>(threadIdx.x) & (kWarpWidth - 1); }

    template <class F>
    __device__ __forceinline__ void for_each_lane(F&& f) {
        f(lane());
    }

    /// v of lane `src` in every lane; any trivially copyable T of whole 32-bit words (floats, ints, Aabb).
    template <class T>
    __device__ __forceinline__ T broadcast(const Lanes<T>& v, int src) const {
        static_assert(sizeof(T) % 4 == 0, "broadcast moves whole 32-bit words");
        constexpr int kWords = sizeof(T) / 4;
        std::uint32_t words[kWords];
        __builtin_memcpy(words, &v.v, sizeof(T));
#pragma unroll
        for (int k = 0; k < kWords; ++k) words[k] = __shfl_sync(kFullMask, words[k], src);
        T out;
        __builtin_memcpy(&out, words, sizeof(T));
        return out;
    }

    __device__ __forceinline__ std::uint32_t ballot(const Lanes<bool>& pred) const {
        return __ballot_sync(kFullMask, pred.v);
    }

    __device__ __forceinline__ Lanes<float> reduce_min(const Lanes<float>& v, int group) const {
        float x = v.v;
        for (int offset = 1; offset < group; offset *= 2) x = fmin_hd(x, __shfl_xor_sync(kFullMask, x, offset));
        return {x};
    }

    __device__ __forceinline__ Lanes<float> reduce_max(const Lanes<float>& v, int group) const {
        float x = v.v;
        for (int offset = 1; offset < group; offset *= 2) x = fmax_hd(x, __shfl_xor_sync(kFullMask, x, offset));
        return {x};
    }

    __device__ __forceinline__ void sync() const { __syncwarp(kFullMask); }
};

}  // namespace trbvh::cuda
