// The CPU backend of trbvh/trace.hpp: OpenMP over chunks of rays; within a chunk each thread keeps several
// rays in flight (core/traversal.hpp's RayTraversal) and steps them in turn. A binary BVH walk is a chain of
// dependent loads and compares, so one ray alone leaves the core waiting on memory most of the time;
// interleaving independent rays overlaps those waits.
#include "trbvh/trace.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "cpu/parallel.hpp"

namespace trbvh {

namespace {

/// Rays per OpenMP work item: enough to keep all rays in flight busy most of the chunk, few enough to
/// balance chunks of unequal cost between threads.
constexpr std::int64_t kRaysPerChunk = 1024;

/// Rays in flight per thread.
constexpr int kRaysInFlight = 8;

Ray ray_at(const RaysView& rays, std::size_t i) {
    const float* o = rays.origins + i * rays.origin_stride;
    const float* d = rays.directions + i * rays.direction_stride;
    const float tmin = rays.tmin ? rays.tmin[i * rays.tmin_stride] : 0.0f;
    const float tmax = rays.tmax ? rays.tmax[i * rays.tmax_stride] : std::numeric_limits<float>::infinity();
    return {{o[0], o[1], o[2]}, {d[0], d[1], d[2]}, tmin, tmax};
}

/// Throws std::invalid_argument naming `name` when a batch of `count` entries has no array.
void require_array(const void* p, std::size_t count, const char* name) {
    if (p == nullptr && count > 0)
        throw std::invalid_argument(std::string(name) + ": null pointer for " + std::to_string(count) + " rays");
}

void require_rays(const RaysView& rays) {
    require_array(rays.origins, rays.count, "rays.origins");
    require_array(rays.directions, rays.count, "rays.directions");
}

/// Traces every ray of `rays` and calls finish(i, walk) for each ray that could be traced and miss(i) for
/// each that could not (an invalid ray, or an empty BVH). With `CountSteps`, steps[i] receives the number of
/// step() calls ray i took (0 for a ray not traced); without it `steps` is unused and the loop is unchanged.
template <bool AnyHit, bool CountSteps, class Finish, class Miss>
void trace_all(const Bvh& bvh, const RaysView& rays, int threads, const Finish& finish, const Miss& miss,
               std::int32_t* steps) {
    const std::int64_t n = static_cast<std::int64_t>(rays.count);
    const auto untraced = [&](std::size_t i) {
        if constexpr (CountSteps) steps[i] = 0;
        miss(i);
    };
    const TraceCopy& trace = bvh.trace();
    if (trace.nodes.empty()) {
        for (std::int64_t i = 0; i < n; ++i) untraced(static_cast<std::size_t>(i));
        return;
    }
    const TraceNode* nodes = trace.nodes.data();
    const Triangle* triangles = trace.triangles.data();
    const std::size_t stack_size = static_cast<std::size_t>(trace.stack_size);
    const std::int64_t num_chunks = (n + kRaysPerChunk - 1) / kRaysPerChunk;
#pragma omp parallel num_threads(cpu::resolve_threads(threads))
    {
        std::vector<TraceStackEntry> stacks(kRaysInFlight * stack_size);
        RayTraversal<AnyHit> walks[kRaysInFlight];
        std::size_t ray_of[kRaysInFlight];
        std::int32_t steps_of[kRaysInFlight];
        bool busy[kRaysInFlight];
#pragma omp for schedule(dynamic, 1)
        for (std::int64_t chunk = 0; chunk < num_chunks; ++chunk) {
            std::size_t next = static_cast<std::size_t>(chunk * kRaysPerChunk);
            const std::size_t end = static_cast<std::size_t>(std::min(n, (chunk + 1) * kRaysPerChunk));
            // Gives slot k the chunk's next valid ray; false when the chunk has none left.
            const auto feed = [&](int k) {
                while (next < end) {
                    const std::size_t i = next++;
                    TraceRay ray;
                    if (prepare_ray(ray_at(rays, i), ray)) {
                        walks[k].start(ray, &stacks[k * stack_size]);
                        ray_of[k] = i;
                        if constexpr (CountSteps) steps_of[k] = 0;
                        return true;
                    }
                    untraced(i);
                }
                return false;
            };
            int in_flight = 0;
            for (int k = 0; k < kRaysInFlight; ++k) in_flight += busy[k] = feed(k);
            while (in_flight > 0) {
                for (int k = 0; k < kRaysInFlight; ++k) {
                    if (!busy[k]) continue;
                    walks[k].step(nodes, triangles);
                    if constexpr (CountSteps) ++steps_of[k];
                    if (!walks[k].done) continue;
                    if constexpr (CountSteps) steps[ray_of[k]] = steps_of[k];
                    finish(ray_of[k], walks[k]);
                    if (!(busy[k] = feed(k))) --in_flight;
                }
            }
        }
    }
}

}  // namespace

void intersect(const Bvh& bvh, const RaysView& rays, const HitsView& hits, int threads) {
    require_rays(rays);
    require_array(hits.t, rays.count, "hits.t");
    require_array(hits.prim, rays.count, "hits.prim");
    require_array(hits.u, rays.count, "hits.u");
    require_array(hits.v, rays.count, "hits.v");
    require_thread_count(threads);
    const auto miss = [&](std::size_t i) {
        hits.t[i] = std::numeric_limits<float>::infinity();
        hits.prim[i] = -1;
        hits.u[i] = 0.0f;
        hits.v[i] = 0.0f;
    };
    const auto finish = [&](std::size_t i, const RayTraversal<false>& walk) {
        if (!walk.found) return miss(i);
        hits.t[i] = walk.hit.t;
        hits.prim[i] = bvh.prim_ids[walk.hit.ref];
        hits.u[i] = walk.hit.u;
        hits.v[i] = walk.hit.v;
    };
    if (hits.steps != nullptr) {
        trace_all<false, true>(bvh, rays, threads, finish, miss, hits.steps);
    } else {
        trace_all<false, false>(bvh, rays, threads, finish, miss, nullptr);
    }
}

void occluded(const Bvh& bvh, const RaysView& rays, std::uint8_t* out, int threads) {
    require_rays(rays);
    require_array(out, rays.count, "out");
    require_thread_count(threads);
    trace_all<true, false>(
        bvh, rays, threads, [&](std::size_t i, const RayTraversal<true>& walk) { out[i] = walk.found; },
        [&](std::size_t i) { out[i] = 0; }, nullptr);
}

}  // namespace trbvh
