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

/// Pinned host words of the calling thread, for device values copied down without waiting; they hold
/// the values after the next synchronize. Each user owns a fixed slot.
enum PinnedSlot { kPinnedInputCheck = 0, kPinnedCollapse = 2, kPinnedPresplit = 4, kPinnedWords = 4 + 140 };
std::uint64_t* pinned_words();

}  // namespace trbvh::cuda
