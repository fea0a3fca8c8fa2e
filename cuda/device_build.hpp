// The CUDA build pipeline (paper Fig. 3, every stage on the GPU): references ─▶ [pre-split §5] ─▶
// Morton codes ─▶ CUB radix sort ─▶ Karras 2012 hierarchy ─▶ bottom-up fit ─▶ treelet rounds (§4) ─▶
// leaf collapse. For the same input and config the result equals the CPU build's array for array.
#pragma once

#include <cstddef>
#include <cstdint>

#include "device_bvh.hpp"
#include "trbvh/config.hpp"
#include "trbvh/mesh.hpp"

namespace trbvh::cuda {

/// A triangle mesh in device memory, laid out as MeshView. `producer_stream` is the stream that wrote
/// the arrays (as __cuda_array_interface__ names it), 0 when nothing needs waiting for.
struct DeviceMeshView {
    const float* vertices = nullptr;
    std::size_t num_vertices = 0;
    const std::uint32_t* faces = nullptr;
    std::size_t num_faces = 0;
    bool signed_faces = false;
    std::uintptr_t producer_stream = 0;
};

/// Builds on the GPU from arrays already there, without a host copy. Throws std::invalid_argument on
/// bad input (as trbvh::build), OutOfDeviceMemory (std::bad_alloc) when the card is full and
/// std::runtime_error on any other CUDA error.
DeviceBvh build(const DeviceMeshView& mesh, const BuildConfig& config);

/// Uploads a host mesh once and builds from the device copy.
DeviceBvh build(const MeshView& mesh, const BuildConfig& config);

/// Orders the backend's next work after what `producer` (a stream as __cuda_array_interface__ names it: 1
/// the legacy default stream, 2 the per-thread default stream, else a cudaStream_t) has issued so far.
void wait_for_stream(std::uintptr_t producer);

/// The cudaStream_t every build runs on, as an opaque handle (for producers that sync to a consumer's stream).
void* backend_stream_handle();

}  // namespace trbvh::cuda
