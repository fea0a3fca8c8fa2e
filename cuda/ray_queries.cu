// The ray kernels of device_trace.hpp: one thread per ray, the while-while traversal of Aila & Laine (HPG
// 2009, §3): an inner loop descends internal nodes until the ray holds a leaf, a second one tests the leaf's
// triangles, so that the threads of a warp gather at node fetches and at triangle tests rather than
// alternating between the two. A node is one 64-byte TraceNode read as four 16-byte loads that serve both
// children's slab tests. The order of visits is exactly core/traversal.hpp's RayTraversal (nearer child first,
// ties to the first child; deferred children popped unless they start beyond the nearest hit), so the hits,
// and the steps counted, equal the CPU's.
#include <math_constants.h>

#include <algorithm>
#include <stdexcept>
#include <string>

#include "cuda_check.hpp"
#include "device_address.hpp"
#include "device_trace.hpp"
#include "launch.cuh"
#include "stream.hpp"
#include "trbvh/core/traversal.hpp"

namespace trbvh::cuda {

namespace {

/// Threads per block of the ray kernels.
constexpr int kTraceBlock = 128;

/// Deferred children a thread keeps in local memory; deeper trees get a stack in device memory.
constexpr int kLocalStack = 64;

/// Bytes of device memory the stacks of deep trees may take: fewer threads then loop over the rays.
constexpr std::size_t kGlobalStackBytes = std::size_t{256} << 20;

struct TraceArgs {
    const TraceNode* __restrict__ nodes;
    const Triangle* __restrict__ triangles;
    const std::int32_t* __restrict__ prim_ids;
    bool has_nodes;
    DeviceRays rays;
    DeviceHits hits;
    std::uint8_t* occluded;
    TraceStackEntry* global_stack;  ///< stack_size entries per thread of the grid (deep trees only)
    std::int32_t stack_size;
};

__device__ __forceinline__ Ray ray_at(const DeviceRays& r, std::size_t i) {
    const float* o = r.origins + i * r.origin_stride;
    const float* d = r.directions + i * r.direction_stride;
    const float tmin = r.tmin ? r.tmin[i * r.tmin_stride] : r.tmin_value;
    const float tmax = r.tmax ? r.tmax[i * r.tmax_stride] : r.tmax_value;
    return {{o[0], o[1], o[2]}, {d[0], d[1], d[2]}, tmin, tmax};
}

/// Traverses one prepared ray (see the file comment); returns whether anything was hit, and in `hit` the
/// nearest hit (any hit under AnyHit). `steps` counts the nodes and leaves visited, as RayTraversal::step().
template <bool AnyHit, bool CountSteps>
__device__ __forceinline__ bool trace_ray(const TraceNode* __restrict__ nodes, const Triangle* __restrict__ triangles,
                                          const TraceRay& ray, TraceStackEntry* stack, RefHit& hit, int& steps) {
    float tmax = ray.tmax;
    std::int32_t child = 0, count = 0;
    int top = 0;
    bool found = false;
    const bool hx = ray.enter_hi[0], hy = ray.enter_hi[1], hz = ray.enter_hi[2];
    // Resumes at the next deferred child the ray can still reach before the nearest hit.
    const auto pop = [&]() {
        do {
            if (top == 0) return false;
            --top;
        } while (stack[top].tnear > tmax);
        child = stack[top].child;
        count = stack[top].count;
        return true;
    };
    while (true) {
        while (count == 0) {  // internal nodes
            if (CountSteps) ++steps;
            const float4* p = reinterpret_cast<const float4*>(nodes + child);
            // bounds[4·axis + 2·side + c]: per axis [lo 0, lo 1, hi 0, hi 1]; the entry plane is hi where dir < 0.
            const float4 bx = __ldg(p), by = __ldg(p + 1), bz = __ldg(p + 2);
            const int4 links = __ldg(reinterpret_cast<const int4*>(p + 3));  // child[0], child[1], count[0], count[1]
            float tnear0, tnear1;
            const bool hit0 = slab_test(hx ? bx.z : bx.x, hy ? by.z : by.x, hz ? bz.z : bz.x, hx ? bx.x : bx.z,
                                        hy ? by.x : by.z, hz ? bz.x : bz.z, ray, tmax, tnear0);
            const bool hit1 = slab_test(hx ? bx.w : bx.y, hy ? by.w : by.y, hz ? bz.w : bz.y, hx ? bx.y : bx.w,
                                        hy ? by.y : by.w, hz ? bz.y : bz.w, ray, tmax, tnear1);
            if (!hit0 && !hit1) {
                if (!pop()) return found;
                continue;
            }
            const bool first_is_1 = hit0 && hit1 ? tnear1 < tnear0 : hit1;
            if (hit0 && hit1) {
                stack[top] = first_is_1 ? TraceStackEntry{links.x, links.z, tnear0}
                                        : TraceStackEntry{links.y, links.w, tnear1};
                ++top;
            }
            child = first_is_1 ? links.y : links.x;
            count = first_is_1 ? links.w : links.z;
        }
        if (CountSteps) ++steps;  // a leaf: the references [child, child + count)
        for (std::int32_t ref = child; ref < child + count; ++ref) {
            float t, u, v;
            if (!intersect_triangle(triangles[ref], ray, tmax, t, u, v)) continue;
            hit = {t, ref, u, v};
            found = true;
            if (AnyHit) return true;
            tmax = t;
        }
        if (!pop()) return found;
    }
}

template <bool AnyHit, bool CountSteps, bool LocalStack>
__global__ void __launch_bounds__(kTraceBlock) trace_rays(TraceArgs a) {
    TraceStackEntry local[LocalStack ? kLocalStack : 1];
    const std::size_t thread = static_cast<std::size_t>(blockIdx.x) * blockDim.x + threadIdx.x;
    TraceStackEntry* stack = LocalStack ? local : a.global_stack + thread * static_cast<std::size_t>(a.stack_size);
    const std::size_t stride = static_cast<std::size_t>(gridDim.x) * blockDim.x;
    for (std::size_t i = thread; i < a.rays.count; i += stride) {
        TraceRay ray;
        RefHit hit{};
        int steps = 0;
        const bool found = a.has_nodes && prepare_ray(ray_at(a.rays, i), ray) &&
                           trace_ray<AnyHit, CountSteps>(a.nodes, a.triangles, ray, stack, hit, steps);
        if (AnyHit) {
            a.occluded[i] = found;
            continue;
        }
        a.hits.t[i] = found ? hit.t : CUDART_INF_F;
        a.hits.prim[i] = found ? a.prim_ids[hit.ref] : -1;
        a.hits.u[i] = found ? hit.u : 0.0f;
        a.hits.v[i] = found ? hit.v : 0.0f;
        if (CountSteps) a.hits.steps[i] = steps;
    }
}

/// Refuses a null array, or one the kernel cannot read or write, for `count` rays.
void require(const void* p, std::size_t count, const char* name) {
    if (p == nullptr && count > 0)
        throw std::invalid_argument(std::string(name) + ": null pointer for " + std::to_string(count) + " rays");
    require_device_readable(p, count, name);
}

/// Launches the kernel for `a` on the backend's stream between two events; waits and returns the GPU ms.
template <bool AnyHit, bool CountSteps>
float launch(TraceArgs a) {
    require(a.rays.origins, a.rays.count, "rays.origins");
    require(a.rays.directions, a.rays.count, "rays.directions");
    if (a.rays.tmin) require(a.rays.tmin, a.rays.count, "rays.tmin");
    if (a.rays.tmax) require(a.rays.tmax, a.rays.count, "rays.tmax");
    if (a.rays.count == 0) return 0.0f;
    cudaStream_t s = backend_stream();
    const bool local = a.stack_size <= kLocalStack;
    DeviceBuffer<TraceStackEntry> stacks;
    unsigned blocks = blocks_for(a.rays.count, kTraceBlock);
    if (!local) {  // fewer threads, each with a stack of the tree's depth in device memory
        const std::size_t per_thread = static_cast<std::size_t>(a.stack_size) * sizeof(TraceStackEntry);
        const std::size_t threads = std::max<std::size_t>(kTraceBlock, kGlobalStackBytes / per_thread);
        blocks = std::min<unsigned>(blocks, blocks_for(threads, kTraceBlock));
        stacks = DeviceBuffer<TraceStackEntry>(static_cast<std::size_t>(blocks) * kTraceBlock * a.stack_size,
                                               "ray traversal stacks");
        a.global_stack = stacks.data();
    }
    cudaEvent_t start, stop;
    check(cudaEventCreate(&start), "cudaEventCreate");
    cudaError_t err = cudaEventCreate(&stop);
    if (err != cudaSuccess) {
        cudaEventDestroy(start);
        check(err, "cudaEventCreate");
    }
    float ms = 0.0f;
    err = cudaEventRecord(start, s);
    if (err == cudaSuccess) {
        if (local) {
            trace_rays<AnyHit, CountSteps, true><<<blocks, kTraceBlock, 0, s>>>(a);
        } else {
            trace_rays<AnyHit, CountSteps, false><<<blocks, kTraceBlock, 0, s>>>(a);
        }
        err = cudaGetLastError();
    }
    if (err == cudaSuccess) err = cudaEventRecord(stop, s);
    if (err == cudaSuccess) err = cudaEventSynchronize(stop);
    if (err == cudaSuccess) err = cudaEventElapsedTime(&ms, start, stop);
    cudaEventDestroy(start);
    cudaEventDestroy(stop);
    check(err, AnyHit ? "the occluded kernel" : "the intersect kernel");
    return ms;
}

/// The stack a ray needs: the tree's depth, read down from the device at a device-built trace's first query.
std::int32_t stack_size(const DeviceTrace& trace) {
    if (trace.stack_size == 0) {
        std::int32_t depth = 0;
        if (trace.depth.size()) {
            check(cudaMemcpyAsync(&depth, trace.depth.data(), sizeof depth, cudaMemcpyDeviceToHost, backend_stream()),
                  "reading the tree's depth");
            synchronize("reading the tree's depth");
        }
        trace.stack_size = std::max<std::int32_t>(1, depth);
    }
    return trace.stack_size;
}

TraceArgs trace_args(const DeviceTrace& trace, const DeviceRays& rays) {
    TraceArgs a{};
    a.nodes = trace.nodes.data();
    a.triangles = trace.triangles.data();
    a.prim_ids = trace.prim_ids;
    a.has_nodes = trace.nodes.size() > 0;
    a.rays = rays;
    a.stack_size = stack_size(trace);
    return a;
}

}  // namespace

float intersect(const DeviceTrace& trace, const DeviceRays& rays, const DeviceHits& hits) {
    require(hits.t, rays.count, "hits.t");
    require(hits.prim, rays.count, "hits.prim");
    require(hits.u, rays.count, "hits.u");
    require(hits.v, rays.count, "hits.v");
    if (hits.steps) require(hits.steps, rays.count, "hits.steps");
    TraceArgs a = trace_args(trace, rays);
    a.hits = hits;
    return hits.steps ? launch<false, true>(a) : launch<false, false>(a);
}

float occluded(const DeviceTrace& trace, const DeviceRays& rays, std::uint8_t* out) {
    require(out, rays.count, "out");
    TraceArgs a = trace_args(trace, rays);
    a.occluded = out;
    return launch<true, false>(a);
}

}  // namespace trbvh::cuda
