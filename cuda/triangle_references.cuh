// Stage 0 on the GPU: one reference (box + triangle id) per input triangle.
#pragma once

#include "device_build.hpp"
#include "device_tree.cuh"

namespace trbvh::cuda {

DeviceReferences triangle_references(const DeviceMeshView& mesh);

}  // namespace trbvh::cuda
