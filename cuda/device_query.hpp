// Host-side queries of the CUDA runtime.
#pragma once

#include <string>

namespace trbvh::cuda {

/// Number of visible CUDA devices; 0 when there is no driver or no card.
int device_count();

/// Why device_count() is 0, as the CUDA runtime says it (e.g. "cudaErrorInsufficientDriver: CUDA driver
/// version is insufficient for CUDA runtime version"); empty when the query succeeds.
std::string device_error();

/// The CUDA runtime version linked into the library (e.g. 13000).
int runtime_version();

}  // namespace trbvh::cuda
