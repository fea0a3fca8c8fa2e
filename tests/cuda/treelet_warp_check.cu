// Compile check: the treelet code of trbvh/core instantiated with a warp of real CUDA intrinsics, in a
// kernel that restructures one treelet per warp (the CUDA backend's driver is built the same way).
#include <cstring>

#include "trbvh/core/treelet.hpp"

struct HardwareWarp {
    static constexpr int kWidth = 32;
    static constexpr unsigned kAll = 0xffffffffu;

    template <class T>
    struct Lanes {
        T v;
        __device__ T& operator[](int) { return v; }
        __device__ const T& operator[](int) const { return v; }
    };

    template <class F>
    __device__ void for_each_lane(F&& f) {
        f(static_cast<int>(threadIdx.x & 31u));
    }

    template <class T>
    __device__ T broadcast(const Lanes<T>& x, int src) const {
        static_assert(sizeof(T) % 4 == 0, "values of whole 32-bit words");
        unsigned words[sizeof(T) / 4];
        memcpy(words, &x.v, sizeof(T));
        for (unsigned& w : words) w = __shfl_sync(kAll, w, src);
        T out;
        memcpy(&out, words, sizeof(T));
        return out;
    }

    __device__ unsigned ballot(const Lanes<bool>& pred) const { return __ballot_sync(kAll, pred.v); }

    __device__ Lanes<float> reduce_min(Lanes<float> x, int group) const {
        for (int offset = 1; offset < group; offset *= 2)
            x.v = trbvh::fmin_hd(x.v, __shfl_xor_sync(kAll, x.v, offset));
        return x;
    }

    __device__ Lanes<float> reduce_max(Lanes<float> x, int group) const {
        for (int offset = 1; offset < group; offset *= 2)
            x.v = trbvh::fmax_hd(x.v, __shfl_xor_sync(kAll, x.v, offset));
        return x;
    }

    __device__ void sync() const { __syncwarp(); }
};

constexpr int kWarpsPerBlock = 4;

__global__ void restructure_treelets(trbvh::TreeArrays tree, const int* roots, int num_roots, int n,
                                     const trbvh::SubsetSchedule* schedule, trbvh::SahParams sah, int* rewritten) {
    __shared__ trbvh::TreeletScratch scratch[kWarpsPerBlock];
    const int warp_in_block = static_cast<int>(threadIdx.x / 32u);
    HardwareWarp warp;
    for (int i = static_cast<int>(blockIdx.x) * kWarpsPerBlock + warp_in_block; i < num_roots;
         i += static_cast<int>(gridDim.x) * kWarpsPerBlock)
        if (trbvh::restructure_treelet(warp, tree, roots[i], n, *schedule, sah, scratch[warp_in_block]) &&
            (threadIdx.x & 31u) == 0)
            atomicAdd(rewritten, 1);
}
