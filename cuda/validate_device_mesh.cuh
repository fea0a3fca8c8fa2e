// Input checks of a mesh in device memory, with the messages of trbvh::validate_mesh: a
// std::invalid_argument naming the array and its first bad row.
#pragma once

#include "device_build.hpp"

namespace trbvh::cuda {

/// Finds the first non-finite vertex row and the first face row with an index out of range on the GPU
/// and throws for the first of them (vertices first, as the CPU does).
void validate_device_mesh(const DeviceMeshView& mesh);

}  // namespace trbvh::cuda
