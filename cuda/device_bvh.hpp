// The final BVH of a CUDA build, left in device memory: the same arrays and layout as trbvh::Bvh
// (pre-order nodes, node 0 the root; see trbvh/bvh.hpp), so that to_host() gives the CPU's arrays.
#pragma once

#include <cstdint>
#include <map>
#include <string>

#include "device_memory.hpp"
#include "device_trace_copy.hpp"
#include "trbvh/bvh.hpp"

namespace trbvh::cuda {

struct DeviceBvh {
    DeviceBuffer<Aabb> box;
    DeviceBuffer<std::int32_t> left, right;
    DeviceBuffer<std::int32_t> prim_start, prim_count;
    DeviceBuffer<std::int32_t> prim_ids;
    std::size_t num_nodes = 0;
    std::size_t num_references = 0;

    SahParams sah{};
    std::string builder;
    std::size_t num_triangles = 0;
    std::size_t num_split_references = 0;     ///< references the builder partitioned (after §5)
    std::map<std::string, double> stage_ms;  ///< GPU time of each stage (CUDA events)
    std::size_t peak_device_bytes = 0;        ///< the backend pool's peak during the build, output included
    std::size_t peak_working_bytes = 0;       ///< the same without the radix sort's temporaries and the output
    DeviceTrace trace;  ///< what ray queries read, made on the GPU as the build's last stage (trace_copy.cuh)

    /// Copies every array to the host.
    Bvh to_host() const;

    /// Copies the arrays into caller memory: bounds num_nodes×6 floats ([lo, hi] per node), left and
    /// right num_nodes each, prim_start and prim_count num_nodes each, prim_ids num_references.
    void download(float* bounds, std::int32_t* left_out, std::int32_t* right_out, std::int32_t* prim_start_out,
                  std::int32_t* prim_count_out, std::int32_t* prim_ids_out) const;
};

}  // namespace trbvh::cuda
