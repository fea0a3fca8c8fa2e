// The check that an address given by a caller (a mesh or rays in device memory) is one the backend's
// kernels can read: a kernel reading pageable host memory or another device's memory faults, and the
// fault leaves the process's CUDA context unusable.
#pragma once

#include <cstddef>

namespace trbvh::cuda {

/// Throws std::invalid_argument naming `name` when `p` (holding `rows` rows; nothing is checked for 0) is
/// not memory the current device can read: not a CUDA address, host memory, or another device's memory.
void require_device_readable(const void* p, std::size_t rows, const char* name);

}  // namespace trbvh::cuda
