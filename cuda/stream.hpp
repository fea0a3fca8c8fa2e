// The one CUDA stream the backend runs on, created on first use, and the memory pool it allocates from
// (device_memory.hpp).
#pragma once

#include <cuda_runtime.h>

#include <cstdint>

namespace trbvh::cuda {

/// A non-blocking stream of the current device, shared by every build of this process.
cudaStream_t backend_stream();

/// Waits until the backend's stream is idle; throws on an error of the work it ran.
void synchronize(const char* what);

}  // namespace trbvh::cuda
