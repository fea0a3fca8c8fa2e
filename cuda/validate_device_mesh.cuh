// Input checks of a mesh in device memory, with the messages of trbvh::validate_mesh: a
// std::invalid_argument naming the array and its first bad row.
#pragma once

#include "device_build.hpp"

namespace trbvh::cuda {

/// The input check of a device mesh. The constructor refuses what the host can see (too many triangles,
/// addresses the device cannot read) and enqueues a kernel that finds the first non-finite vertex row and
/// the first face row with an index out of range; raise_if_bad() reads its result after a synchronize.
/// Until then the build runs on: its kernels never index outside the vertex array.
class InputCheck {
public:
    explicit InputCheck(const DeviceMeshView& mesh);

    /// After a synchronize of the backend's stream: throws for the first bad row, vertices first, as the
    /// CPU does.
    void raise_if_bad() const;

private:
    DeviceMeshView mesh_;
};

}  // namespace trbvh::cuda
