// Launch geometry shared by the kernels of the CUDA backend.
#pragma once

#include <cstddef>

namespace trbvh::cuda {

constexpr int kBlockSize = 256;

/// Blocks of kBlockSize threads covering n items, one thread each.
inline unsigned blocks_for(std::size_t n, int block = kBlockSize) {
    return static_cast<unsigned>((n + static_cast<std::size_t>(block) - 1) / static_cast<std::size_t>(block));
}

}  // namespace trbvh::cuda
