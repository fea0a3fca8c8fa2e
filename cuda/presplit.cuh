// Triangle pre-splitting (paper §5) on the GPU: the priorities p_t of Eq. 5 and 6, the scale D of §5.1
// (Eq. 3 and 4 and bisection, each Σ a GPU reduction) and the split tasks, processed by a per-warp pool
// in shared memory: the warp repeatedly takes up to 32 tasks, one per lane, splits them and puts the
// pieces that still have splits back; when fewer than 32 tasks remain it fetches more triangles, and once
// there are none left, it takes tasks that warps with full pools hand over while it waits. The
// per-triangle and per-task math is core/split.hpp, shared with the CPU's cpu/presplit.cpp.
//
// The output equals the CPU's: triangle t owns s_t + 1 slots from a prefix sum over s_t + 1, and a task
// of s splits owns s + 1 consecutive slots; its first piece takes the first s_a + 1 of them, the second
// the rest. Each reference lands in the slot of its depth-first position, whatever order the pool ran
// the tasks in; slots left empty by pieces too thin to cut are squeezed out in order at the end.
#pragma once

#include <functional>

#include "device_build.hpp"
#include "device_tree.cuh"

namespace trbvh::cuda {

/// The references after pre-splitting with budget β (at most ⌊β·m⌋ more than the m triangles); their
/// morton_bounds is the grid of the unsplit triangles, whose planes the splits follow (§5.2), and their
/// box array has room for the tree's boxes (DeviceTree). It reads the mesh as triangle_references() does, safely
/// before the input check's verdict is known; `after_first_sync` runs once the search for D has synchronized
/// with the host (the input check's verdict waits for it), unless the budget allows no split.
DeviceReferences presplit(const DeviceMeshView& mesh, DeviceReferences triangles, float beta,
                          const std::function<void()>& after_first_sync);

}  // namespace trbvh::cuda
