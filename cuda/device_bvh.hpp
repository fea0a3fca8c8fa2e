// The final BVH of a CUDA build, left in device memory: the same arrays and layout as trbvh::Bvh
// (pre-order nodes, node 0 the root; see trbvh/bvh.hpp), so that to_host() gives the CPU's arrays.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "device_memory.hpp"
#include "device_trace_copy.hpp"
#include "trbvh/bvh.hpp"

namespace trbvh::cuda {

/// The trace copy of a device build, made on the first ray query as a CPU build's is (trbvh/lazy_trace_copy.hpp):
/// a build that is never traced does not pay for it. Until then the build keeps the mesh it was built from, in
/// its own device arrays (the caller's may change or be freed after the build).
struct LazyDeviceTrace {
    std::mutex lock;
    bool made = false;
    DeviceBuffer<float> vertices;       ///< the mesh's vertices, freed once the trace copy is made
    DeviceBuffer<std::uint32_t> faces;  ///< its faces, indexed by the BVH's prim_ids; freed with the vertices
    std::size_t num_vertices = 0;
    DeviceTrace trace;                  ///< its depth set by the build's collapse, the rest by the first query
    double ms = -1.0;                   ///< GPU ms that making the trace copy took (CUDA events); negative until made
};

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
    std::unique_ptr<LazyDeviceTrace> lazy_trace = std::make_unique<LazyDeviceTrace>();

    /// What ray queries read (trace_copy.cuh): made at the first call, from the mesh the build kept.
    const DeviceTrace& trace() const;
    /// GPU ms that making the trace copy took; negative until the first ray query made it.
    double trace_copy_ms() const;

    /// Copies every array to the host.
    Bvh to_host() const;

    /// Copies the arrays into caller memory: bounds num_nodes×6 floats ([lo, hi] per node), left and
    /// right num_nodes each, prim_start and prim_count num_nodes each, prim_ids num_references.
    void download(float* bounds, std::int32_t* left_out, std::int32_t* right_out, std::int32_t* prim_start_out,
                  std::int32_t* prim_count_out, std::int32_t* prim_ids_out) const;
};

}  // namespace trbvh::cuda
