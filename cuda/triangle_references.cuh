// Stage 0 on the GPU: one reference (box + triangle id) per input triangle.
#pragma once

#include "device_build.hpp"
#include "device_tree.cuh"

namespace trbvh::cuda {

/// Needs at least one vertex when there are faces (an index out of range reads vertex 0). With
/// `room_for_tree` the box array has 2m entries, for the tree to take over (DeviceTree).
DeviceReferences triangle_references(const DeviceMeshView& mesh, bool room_for_tree);

}  // namespace trbvh::cuda
