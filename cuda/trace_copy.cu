// The trace copy on the GPU (trace_copy.cuh), made at a device build's first ray query, and the upload of a CPU
// build's (device_trace.hpp).

#include <algorithm>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "cuda_check.hpp"
#include "device_scan.cuh"
#include "device_trace.hpp"
#include "launch.cuh"
#include "stage_events.hpp"
#include "stream.hpp"
#include "trace_copy.cuh"

namespace trbvh::cuda {

namespace {

/// Whether the triangle's cross product is exactly zero, evaluated in double precision as
/// cpu::make_trace_copy does (the same operations, no contraction: the same verdict).
__device__ bool zero_area(const Vec3& a, const Vec3& b, const Vec3& c) {
    const double e1x = double(b.x) - a.x, e1y = double(b.y) - a.y, e1z = double(b.z) - a.z;
    const double e2x = double(c.x) - a.x, e2y = double(c.y) - a.y, e2z = double(c.z) - a.z;
    return e1y * e2z == e1z * e2y && e1z * e2x == e1x * e2z && e1x * e2y == e1y * e2x;
}

__device__ Vec3 vertex(const float* vertices, std::uint32_t num_vertices, std::uint32_t v) {
    v = v < num_vertices ? v : 0u;  // the input check has refused such a mesh; read nothing outside it
    const float* p = vertices + 3 * static_cast<std::size_t>(v);
    return {p[0], p[1], p[2]};
}

/// Each reference's corners. A thread gathers one triangle into shared memory; the block then writes its
/// triangles out as consecutive words, as 9 stores of a 36-byte stride would each touch 9 times the sectors.
__global__ void gather_triangles(const float* vertices, std::uint32_t num_vertices, const std::uint32_t* faces,
                                 const std::int32_t* prim_ids, std::int64_t num_refs, Triangle* out) {
    constexpr int kWords = sizeof(Triangle) / sizeof(float);
    static_assert(kWords == 9, "a Triangle is its 9 corner coordinates");
    __shared__ float staged[kBlockSize * kWords];  // an odd word stride: a warp's writes hit distinct banks
    const std::int64_t first = blockIdx.x * static_cast<std::int64_t>(blockDim.x);
    const std::int64_t r = first + threadIdx.x;
    if (r < num_refs) {
        const std::uint32_t* f = faces + 3 * static_cast<std::int64_t>(prim_ids[r]);
        Vec3 v[3] = {vertex(vertices, num_vertices, f[0]), vertex(vertices, num_vertices, f[1]),
                     vertex(vertices, num_vertices, f[2])};
        if (zero_area(v[0], v[1], v[2])) v[1] = v[2] = v[0];
        float* t = staged + threadIdx.x * kWords;
        for (int j = 0; j < 3; ++j) {
            t[3 * j] = v[j].x;
            t[3 * j + 1] = v[j].y;
            t[3 * j + 2] = v[j].z;
        }
    }
    __syncthreads();
    const std::int64_t here = num_refs - first < blockDim.x ? num_refs - first : blockDim.x;
    float* dst = reinterpret_cast<float*>(out + first);
    for (std::int64_t w = threadIdx.x; w < here * kWords; w += blockDim.x) dst[w] = staged[w];
}

__global__ void internal_flags(const std::int32_t* left, std::int32_t n, std::int32_t* flag) {
    const std::int32_t i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i < n) flag[i] = left[i] >= 0;
}

/// Internal node i into slot index[i]: its children's boxes, and for each child a node slot or a leaf's range.
/// A single-leaf tree gets one node holding the leaf beside an empty box no ray enters.
__global__ void fill_nodes(const Aabb* box, const std::int32_t* left, const std::int32_t* right,
                           const std::int32_t* prim_start, const std::int32_t* prim_count,
                           const std::int32_t* index, std::int32_t n, TraceNode* out) {
    const std::int32_t i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i >= n) return;
    if (n == 1) {
        TraceNode root{{}, {prim_start[0], prim_start[0]}, {prim_count[0], prim_count[0]}};
        set_child_box(root, 0, box[0]);
        set_child_box(root, 1, Aabb::empty());
        out[0] = root;
        return;
    }
    if (left[i] < 0) return;
    TraceNode node;
    const std::int32_t kids[2] = {left[i], right[i]};
    for (int s = 0; s < 2; ++s) {
        const std::int32_t c = kids[s];
        const bool leaf = left[c] < 0;
        set_child_box(node, s, load_box(box + c));
        node.child[s] = leaf ? prim_start[c] : index[c];
        node.count[s] = leaf ? prim_count[c] : 0;
    }
    out[index[i]] = node;
}

template <class T, class A>
void upload(DeviceBuffer<T>& dst, const std::vector<T, A>& src, const char* what) {
    dst = DeviceBuffer<T>(src.size(), what);
    if (!src.empty())
        check(cudaMemcpyAsync(dst.data(), src.data(), dst.bytes(), cudaMemcpyHostToDevice, backend_stream()), what);
}

}  // namespace

void make_trace_copy(const DeviceBvh& bvh, const DeviceMeshView& mesh, DeviceTrace& out) {
    const auto n = static_cast<std::int32_t>(bvh.num_nodes);
    out.prim_ids = bvh.prim_ids.data();
    cudaStream_t s = backend_stream();
    if (n == 0) {  // no collapse ran, or it had no references: depth 0
        out.depth = DeviceBuffer<std::int32_t>(1, "tree depth");
        check(cudaMemsetAsync(out.depth.data(), 0, sizeof(std::int32_t), s), "tree depth");
        return;
    }
    out.triangles = DeviceBuffer<Triangle>(bvh.num_references, "trace triangles");
    gather_triangles<<<blocks_for(bvh.num_references), kBlockSize, 0, s>>>(
        mesh.vertices, static_cast<std::uint32_t>(mesh.num_vertices < UINT32_MAX ? mesh.num_vertices : UINT32_MAX),
        mesh.faces, bvh.prim_ids.data(), static_cast<std::int64_t>(bvh.num_references), out.triangles.data());
    check_launch("gather_triangles");

    // A binary tree of n nodes has (n - 1) / 2 internal ones; the slot of each is the count of internal nodes
    // before it in pre-order (an exclusive scan of the flags).
    out.nodes = DeviceBuffer<TraceNode>(n == 1 ? 1 : static_cast<std::size_t>(n - 1) / 2, "trace nodes");
    DeviceBuffer<std::int32_t> flag(n, "trace node flags"), index(n, "trace node slots");
    internal_flags<<<blocks_for(n), kBlockSize, 0, s>>>(bvh.left.data(), n, flag.data());
    check_launch("internal_flags");
    exclusive_sum(flag.data(), index.data(), n);
    fill_nodes<<<blocks_for(n), kBlockSize, 0, s>>>(bvh.box.data(), bvh.left.data(), bvh.right.data(),
                                                    bvh.prim_start.data(), bvh.prim_count.data(), index.data(), n,
                                                    out.nodes.data());
    check_launch("fill_nodes");
}

void keep_mesh_for_trace(DeviceBvh& bvh, const DeviceMeshView& mesh) {
    LazyDeviceTrace& lazy = *bvh.lazy_trace;
    cudaStream_t s = backend_stream();
    lazy.num_vertices = mesh.num_vertices;
    lazy.vertices = DeviceBuffer<float>(3 * mesh.num_vertices, "kept vertices");
    lazy.faces = DeviceBuffer<std::uint32_t>(3 * mesh.num_faces, "kept faces");
    if (lazy.vertices.size())
        check(cudaMemcpyAsync(lazy.vertices.data(), mesh.vertices, lazy.vertices.bytes(), cudaMemcpyDeviceToDevice, s),
              "keeping the vertices");
    if (lazy.faces.size())
        check(cudaMemcpyAsync(lazy.faces.data(), mesh.faces, lazy.faces.bytes(), cudaMemcpyDeviceToDevice, s),
              "keeping the faces");
}

const DeviceTrace& DeviceBvh::trace() const {
    LazyDeviceTrace& lazy = *lazy_trace;
    const std::lock_guard<std::mutex> hold(lazy.lock);
    if (!lazy.made) {
        const DeviceMeshView mesh{lazy.vertices.data(), lazy.num_vertices, lazy.faces.data(), lazy.faces.size() / 3,
                                  false, 0};
        StageEvents timer;
        make_trace_copy(*this, mesh, lazy.trace);
        timer.lap("trace_copy");
        std::map<std::string, double> ms;
        timer.collect(ms);
        lazy.vertices.reset();
        lazy.faces.reset();
        lazy.ms = ms["trace_copy"];
        lazy.made = true;
    }
    return lazy.trace;
}

double DeviceBvh::trace_copy_ms() const {
    const std::lock_guard<std::mutex> hold(lazy_trace->lock);
    return lazy_trace->ms;
}

DeviceTrace upload_trace(const Bvh& bvh) {
    DeviceTrace out;
    const TraceCopy& trace = bvh.trace();
    upload(out.nodes, trace.nodes, "uploading the trace nodes");
    upload(out.triangles, trace.triangles, "uploading the trace triangles");
    upload(out.own_prim_ids, bvh.prim_ids, "uploading prim_ids");
    out.prim_ids = out.own_prim_ids.data();
    out.stack_size = std::max<std::int32_t>(1, trace.stack_size);
    synchronize("uploading a BVH");
    return out;
}

}  // namespace trbvh::cuda
