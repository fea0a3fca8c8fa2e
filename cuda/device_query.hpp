// Host-side queries of the CUDA runtime.
#pragma once

namespace trbvh::cuda {

/// Number of visible CUDA devices; 0 when there is no driver or no card.
int device_count();

/// The CUDA runtime version linked into the library (e.g. 13000).
int runtime_version();

}  // namespace trbvh::cuda
