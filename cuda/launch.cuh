// Launch geometry shared by the kernels of the CUDA backend.
#pragma once

#include <cuda_runtime.h>

#include <cstddef>

#include "cuda_check.hpp"

namespace trbvh::cuda {

constexpr int kBlockSize = 256;

/// Blocks of kBlockSize threads covering n items, one thread each.
inline unsigned blocks_for(std::size_t n, int block = kBlockSize) {
    return static_cast<unsigned>((n + static_cast<std::size_t>(block) - 1) / static_cast<std::size_t>(block));
}

/// Blocks of `kernel`, launched with `block` threads and no dynamic shared memory, that fit on the current
/// device at once (at least one), for grids whose blocks loop over their work.
template <class Kernel>
unsigned resident_blocks(Kernel kernel, int block) {
    int device = 0, sms = 0, per_sm = 0;
    check(cudaGetDevice(&device), "cudaGetDevice");
    check(cudaDeviceGetAttribute(&sms, cudaDevAttrMultiProcessorCount, device), "cudaDeviceGetAttribute");
    check(cudaOccupancyMaxActiveBlocksPerMultiprocessor(&per_sm, kernel, block, 0),
          "cudaOccupancyMaxActiveBlocksPerMultiprocessor");
    return static_cast<unsigned>(sms * (per_sm > 0 ? per_sm : 1));
}

}  // namespace trbvh::cuda
