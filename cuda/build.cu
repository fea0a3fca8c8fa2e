// The CUDA build pipeline (paper Fig. 3); every stage runs on the backend's stream and is timed by CUDA
// events. Host synchronization happens only where a size decides an allocation: in the pre-split (D, which
// sizes the references, and the split tasks a full pool left over) and in the leaf collapse (the final node
// and reference counts); the input check's verdict is read at the first of them. The trace copy is made at
// the first ray query, from the mesh the build keeps (trace_copy.cuh).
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
#include "trace_copy.cuh"
#include "treelet_optimization.cuh"
#include "triangle_references.cuh"
#include "trbvh/core/morton.hpp"
#include "validate_device_mesh.cuh"

namespace trbvh::cuda {

namespace {

/// A host mesh's device copy, made by the build itself.
struct UploadedMesh {
    DeviceBuffer<float> vertices;
    DeviceBuffer<std::uint32_t> faces;
};

void require_gpu_builder(Builder b) {
    if (b == Builder::Lbvh || b == Builder::Trbvh) return;
    throw std::invalid_argument(std::string("builder: '") + builder_name(b) +
                                "' has no CUDA implementation (device='cuda' builds: trbvh, lbvh)");
}

/// Device memory of a build: the pool's peak, and the peak of working memory, which leaves out the sort's
/// temporaries (its second key/value buffers and CUB's scratch) and the output BVH (§6 counts memory so).
class MemoryWatch {
public:
    MemoryWatch() : start_(device_memory_in_use()) { reset_device_memory_peak(); }

    /// Around the sort: what is in use while it runs, and the temporaries it adds on top.
    void sort_begins() { take_peak(0); }
    void sort_ends(std::size_t in_use_during_sort, std::size_t temporaries) {
        peak_ = std::max(peak_, in_use_during_sort + temporaries);
        working_ = std::max(working_, in_use_during_sort);
        reset_device_memory_peak();
    }
    /// Before the collapse allocates the output.
    void collapse_begins() { take_peak(0); }
    void finish(DeviceBvh& out) {
        const LazyDeviceTrace& kept = *out.lazy_trace;
        const std::size_t output = out.num_nodes * (sizeof(Aabb) + 4 * sizeof(std::int32_t)) +
                                   out.num_references * sizeof(std::int32_t) + kept.vertices.bytes() +
                                   kept.faces.bytes() + kept.trace.bytes();
        take_peak(output);
        out.peak_device_bytes = std::max(peak_, start_) - start_;
        out.peak_working_bytes = std::max(working_, start_) - start_;
    }

private:
    void take_peak(std::size_t output) {
        const std::size_t p = device_memory_peak();
        peak_ = std::max(peak_, p);
        working_ = std::max(working_, p > output ? p - output : 0);
        reset_device_memory_peak();
    }

    std::size_t start_;
    std::size_t peak_ = 0;
    std::size_t working_ = 0;
};

/// Morton codes, sort, hierarchy and fit: the LBVH of Karras 2012 as §3.1 builds it. With `planned` (two
/// ints: the large-leaf bound and the depth) the fit also decides the collapse (for a tree that no
/// optimization changes afterwards).
DeviceTree build_lbvh_tree(DeviceReferences& refs, const BuildConfig& config, StageEvents& timer,
                           MemoryWatch& memory, std::int32_t* planned) {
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
    // The tree takes the references' box array over when it has room for the tree's boxes too.
    DeviceBuffer<Aabb> separate_boxes;
    if (refs.box.size() < 2 * m) separate_boxes = std::move(refs.box);
    DeviceTree tree(refs);
    lbvh_hierarchy(codes.data(), order.data(), separate_boxes.size() ? separate_boxes.data() : tree.box.data(),
                   refs.prim.data(), tree.view());
    timer.lap("hierarchy");
    codes.reset();
    order.reset();
    refs = DeviceReferences{};
    separate_boxes.reset();
    const CollapsePlan plan{reinterpret_cast<std::int32_t*>(tree.area.data()), planned,
                            planned ? planned + 1 : nullptr};
    bottom_up_fit(tree.view(), config.sah, planned ? &plan : nullptr);
    timer.lap("fit");
    return tree;
}

/// The build from a mesh in device memory. The trace copy's mesh (LazyDeviceTrace) is `uploaded` when the
/// build made the device arrays itself, else a copy of the caller's.
DeviceBvh build_on_device(const DeviceMeshView& mesh, const BuildConfig& config, UploadedMesh* uploaded) {
    require_gpu_builder(config.builder);
    if (mesh.producer_stream != 0) wait_for_stream(mesh.producer_stream);

    DeviceBvh out;
    out.sah = config.sah;
    out.builder = builder_name(config.builder);
    out.num_triangles = mesh.num_faces;
    MemoryWatch memory;
    StageEvents timer;

    // The input check's verdict is read at the first synchronize (the kernels before it read the mesh
    // safely), or at once when there are faces but no vertices.
    const InputCheck input(mesh);
    const auto raise_if_bad_input = [&] { input.raise_if_bad(); };
    if (mesh.num_faces == 0 || mesh.num_vertices == 0) {
        synchronize("checking the input");
        input.raise_if_bad();
    }
    timer.lap("validate");
    if (mesh.num_faces > 0) {
        DeviceReferences refs = triangle_references(mesh, !(config.split_budget > 0));
        timer.lap("references");
        if (config.split_budget > 0) {  // §5; validate() admits it only for the builders that take it
            refs = presplit(mesh, std::move(refs), config.split_budget, raise_if_bad_input);
            timer.lap("presplit");
        }
        out.num_split_references = refs.size();
        const bool may_repeat = refs.size() > mesh.num_faces;
        // The LBVH's collapse is decided by its fit; the treelets change the tree after it.
        DeviceBuffer<std::int32_t> planned(config.builder == Builder::Lbvh ? 2 : 0, "collapse plan counts");
        if (planned.size())
            check(cudaMemsetAsync(planned.data(), 0, planned.bytes(), backend_stream()), "collapse plan counts");
        DeviceTree tree = build_lbvh_tree(refs, config, timer, memory, planned.data());
        if (config.builder == Builder::Trbvh) {  // §3.1, Fig. 3: rounds of treelet optimization (§4)
            optimize_treelets(tree.view(), config);
            timer.lap("optimize");
        }
        memory.collapse_begins();
        leaf_collapse(tree, config.sah, may_repeat, config.builder == Builder::Lbvh, planned.data(), out,
                      raise_if_bad_input);
        timer.lap("collapse");
    }
    // The trace copy waits for the first ray query (DeviceBvh::trace()), as a CPU build's does.
    if (uploaded) {
        out.lazy_trace->vertices = std::move(uploaded->vertices);
        out.lazy_trace->faces = std::move(uploaded->faces);
        out.lazy_trace->num_vertices = mesh.num_vertices;
    } else {
        keep_mesh_for_trace(out, mesh);
    }
    timer.lap("mesh_copy");
    timer.collect(out.stage_ms);
    memory.finish(out);
    return out;
}

}  // namespace

DeviceBvh build(const DeviceMeshView& mesh, const BuildConfig& config) {
    config.validate();
    return build_on_device(mesh, config, nullptr);
}

DeviceBvh build(const MeshView& mesh, const BuildConfig& config) {
    config.validate();
    require_gpu_builder(config.builder);
    UploadedMesh uploaded{DeviceBuffer<float>(3 * mesh.num_vertices, "uploaded vertices"),
                          DeviceBuffer<std::uint32_t>(3 * mesh.num_faces, "uploaded faces")};
    cudaStream_t s = backend_stream();
    if (uploaded.vertices.size())
        check(cudaMemcpyAsync(uploaded.vertices.data(), mesh.vertices, uploaded.vertices.bytes(),
                              cudaMemcpyHostToDevice, s),
              "uploading vertices");
    if (uploaded.faces.size())
        check(cudaMemcpyAsync(uploaded.faces.data(), mesh.faces, uploaded.faces.bytes(), cudaMemcpyHostToDevice, s),
              "uploading faces");
    const DeviceMeshView view{uploaded.vertices.data(), mesh.num_vertices, uploaded.faces.data(), mesh.num_faces,
                              mesh.signed_faces, 0};
    return build_on_device(view, config, &uploaded);
}

}  // namespace trbvh::cuda
