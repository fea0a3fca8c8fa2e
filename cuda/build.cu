// The CUDA build pipeline (paper Fig. 3); every stage runs on the backend's stream and is timed by CUDA
// events. Host synchronization happens only where a size decides an allocation: after the input check
// and inside the leaf collapse (the final node and reference counts).
#include <algorithm>
#include <stdexcept>
#include <string>

#include "bottom_up_fit.cuh"
#include "device_build.hpp"
#include "cuda_check.hpp"
#include "leaf_collapse.cuh"
#include "lbvh_hierarchy.cuh"
#include "morton_codes.cuh"
#include "presplit.cuh"
#include "radix_sort.cuh"
#include "stage_events.hpp"
#include "stream.hpp"
#include "treelet_optimization.cuh"
#include "triangle_references.cuh"
#include "trbvh/core/morton.hpp"
#include "validate_device_mesh.cuh"

namespace trbvh::cuda {

namespace {

void require_gpu_builder(Builder b) {
    if (b == Builder::Lbvh || b == Builder::Trbvh) return;
    throw std::invalid_argument(std::string("builder: '") + builder_name(b) +
                                "' has no CUDA implementation (device='cuda' builds: trbvh, lbvh)");
}

/// Device memory of a build: the pool's peak, with and without the sort's temporaries.
struct MemoryWatch {
    std::size_t start = device_memory_in_use();
    std::size_t peak = 0;       ///< everything
    std::size_t working = 0;    ///< everything but the sort's temporaries

    MemoryWatch() { reset_device_memory_peak(); }

    /// Around the sort: the peak so far, then what the sort adds on top of what is in use.
    void sort_begins() { peak = working = device_memory_peak(); }
    void sort_ends(std::size_t in_use_during_sort, std::size_t temporaries) {
        working = std::max(working, in_use_during_sort);
        peak = std::max(peak, in_use_during_sort + temporaries);
        reset_device_memory_peak();
    }
    void finish(DeviceBvh& out) {
        const std::size_t rest = device_memory_peak();
        out.peak_device_bytes = std::max(peak, rest) - start;
        out.peak_working_bytes = std::max(working, rest) - start;
    }
};

/// Morton codes, sort, hierarchy and fit: the LBVH of Karras 2012 as §3.1 builds it.
DeviceTree build_lbvh_tree(DeviceReferences& refs, const BuildConfig& config, StageEvents& timer,
                           MemoryWatch& memory) {
    const std::size_t m = refs.size();
    DeviceBuffer<std::uint64_t> codes(m, "Morton codes");
    DeviceBuffer<std::int32_t> order(m, "sort order");
    {
        DeviceBuffer<Aabb> bounds = refs.morton_bounds.size() ? std::move(refs.morton_bounds) : centroid_bounds(refs);
        morton_codes(refs, bounds.data(), codes.data(), order.data());
    }
    timer.lap("morton");
    memory.sort_begins();
    const std::size_t in_use = device_memory_in_use();
    memory.sort_ends(in_use, radix_sort_pairs(codes, order, kMortonBits));
    timer.lap("sort");
    DeviceTree tree(static_cast<std::int32_t>(m));
    lbvh_hierarchy(codes.data(), order.data(), refs, tree.view());
    timer.lap("hierarchy");
    codes.reset();
    order.reset();
    refs = DeviceReferences{};
    bottom_up_fit(tree.view(), config.sah);
    timer.lap("fit");
    return tree;
}

}  // namespace

DeviceBvh build(const DeviceMeshView& mesh, const BuildConfig& config) {
    config.validate();
    require_gpu_builder(config.builder);
    if (mesh.producer_stream != 0) wait_for_stream(mesh.producer_stream);

    DeviceBvh out;
    out.sah = config.sah;
    out.builder = builder_name(config.builder);
    out.num_triangles = mesh.num_faces;
    MemoryWatch memory;
    StageEvents timer;

    validate_device_mesh(mesh);
    timer.lap("validate");
    if (mesh.num_faces > 0) {
        DeviceReferences refs = triangle_references(mesh);
        timer.lap("references");
        if (config.split_budget > 0) {  // §5; validate() admits it only for the builders that take it
            refs = presplit(mesh, std::move(refs), config.split_budget);
            timer.lap("presplit");
        }
        out.num_split_references = refs.size();
        DeviceTree tree = build_lbvh_tree(refs, config, timer, memory);
        if (config.builder == Builder::Trbvh) {  // §3.1, Fig. 3: rounds of treelet optimization (§4)
            optimize_treelets(tree.view(), config);
            timer.lap("optimize");
        }
        leaf_collapse(tree, config.sah, out);
        timer.lap("collapse");
    }
    timer.collect(out.stage_ms);
    memory.finish(out);
    return out;
}

DeviceBvh build(const MeshView& mesh, const BuildConfig& config) {
    config.validate();
    require_gpu_builder(config.builder);
    DeviceBuffer<float> vertices(3 * mesh.num_vertices, "uploaded vertices");
    DeviceBuffer<std::uint32_t> faces(3 * mesh.num_faces, "uploaded faces");
    cudaStream_t s = backend_stream();
    if (vertices.size())
        check(cudaMemcpyAsync(vertices.data(), mesh.vertices, vertices.bytes(), cudaMemcpyHostToDevice, s),
              "uploading vertices");
    if (faces.size())
        check(cudaMemcpyAsync(faces.data(), mesh.faces, faces.bytes(), cudaMemcpyHostToDevice, s), "uploading faces");
    DeviceMeshView view{vertices.data(), mesh.num_vertices, faces.data(), mesh.num_faces, mesh.signed_faces, 0};
    return build(view, config);
}

}  // namespace trbvh::cuda
