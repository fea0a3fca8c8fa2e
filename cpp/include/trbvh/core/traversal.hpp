// BVH traversal for one ray: closest hit and any hit over the trace copy of a final BVH.
//
// The layout follows the GPU kernels of Aila & Laine (2009) that the paper measures with (§6): each
// internal node holds the boxes of both its children side by side, so one node fetch serves both slab
// tests, and a leaf is a range of the reference-ordered triangle array. Traversal visits the nearer hit
// child first and keeps the other on a small explicit stack; no recursion. Written once for host and
// device (TRBVH_HD): the caller owns the stack, which needs TraceCopy::stack_size entries (the depth).
#pragma once

#include <cstdint>

#include "trbvh/core/intersect.hpp"

#if defined(__SSE2__) && !defined(__CUDA_ARCH__)
#include <emmintrin.h>
#define TRBVH_SSE_SLABS 1
#endif

namespace trbvh {

/// An internal node of the trace copy, one 64-byte cache line: both children's boxes, and for each child
/// either a node index (count 0) or a leaf's range [child, child + count) of the reference-ordered triangles.
/// bounds[4·axis + 2·side + c] is the lo (side 0) or hi (side 1) plane of child c on the axis, so that a
/// ray picks its entry and exit planes by an offset (TraceRay::enter_hi) rather than by a compare.
struct alignas(64) TraceNode {
    float bounds[12];
    std::int32_t child[2];
    std::int32_t count[2];
};

/// Stores `box` as child c of `node`.
TRBVH_HD void set_child_box(TraceNode& node, int c, const Aabb& box) {
    const float lo[3] = {box.lo.x, box.lo.y, box.lo.z}, hi[3] = {box.hi.x, box.hi.y, box.hi.z};
    for (int a = 0; a < 3; ++a) {
        node.bounds[4 * a + c] = lo[a];
        node.bounds[4 * a + 2 + c] = hi[a];
    }
}

/// The slab tests of both children of `node` (core/intersect.hpp): bit c of the result says whether the ray
/// meets child c's box within [tmin, tmax], and tnear[c] where it enters. On x86 hosts the two tests run
/// side by side in SSE lanes [enter 0, enter 1, leave 0, leave 1]; maxps/minps return their second operand
/// for a NaN just as fmax_hd/fmin_hd do, so both paths give the same answer bit for bit.
TRBVH_HD int child_slab_tests(const TraceNode& node, const TraceRay& ray, float tmax, float tnear[2]) {
    const float* b = node.bounds;
    const int ex = 2 * ray.enter_hi[0], ey = 4 + 2 * ray.enter_hi[1], ez = 8 + 2 * ray.enter_hi[2];
#if defined(TRBVH_SSE_SLABS)
    const auto planes = [](const float* p, int enter) {
        const __m128 e = _mm_loadl_pi(_mm_setzero_ps(), reinterpret_cast<const __m64*>(p + enter));
        return _mm_loadh_pi(e, reinterpret_cast<const __m64*>(p + (enter ^ 2)));
    };
    const auto inverse = [](float near, float far) { return _mm_setr_ps(near, near, far, far); };
    const __m128 tx = _mm_mul_ps(_mm_sub_ps(planes(b, ex), _mm_set1_ps(ray.origin.x)),
                                 inverse(ray.inv_dir.x, ray.inv_dir_far.x));
    const __m128 ty = _mm_mul_ps(_mm_sub_ps(planes(b, ey), _mm_set1_ps(ray.origin.y)),
                                 inverse(ray.inv_dir.y, ray.inv_dir_far.y));
    const __m128 tz = _mm_mul_ps(_mm_sub_ps(planes(b, ez), _mm_set1_ps(ray.origin.z)),
                                 inverse(ray.inv_dir.z, ray.inv_dir_far.z));
    const __m128 enter = _mm_max_ps(tx, _mm_max_ps(ty, _mm_max_ps(tz, _mm_set1_ps(ray.tmin))));
    __m128 leave = _mm_min_ps(tx, _mm_min_ps(ty, _mm_min_ps(tz, _mm_set1_ps(tmax))));
    leave = _mm_movehl_ps(leave, leave);
    tnear[0] = _mm_cvtss_f32(enter);
    tnear[1] = _mm_cvtss_f32(_mm_shuffle_ps(enter, enter, _MM_SHUFFLE(1, 1, 1, 1)));
    return _mm_movemask_ps(_mm_cmple_ps(enter, leave)) & 3;
#else
    int mask = 0;
    for (int c = 0; c < 2; ++c) {
        const bool hit = slab_test(b[ex + c], b[ey + c], b[ez + c], b[(ex ^ 2) + c], b[(ey ^ 2) + c],
                                   b[(ez ^ 2) + c], ray, tmax, tnear[c]);
        mask |= hit ? 1 << c : 0;
    }
    return mask;
#endif
}

/// Starts fetching what visiting child c of `node` reads, while the slab tests decide whether it is visited:
/// on the CPU, where the tree rarely fits the caches, this hides part of the miss. A no-op on the device.
TRBVH_HD void prefetch_child(const TraceNode& node, int c, const TraceNode* nodes, const Triangle* triangles) {
#if !defined(__CUDA_ARCH__)
    const void* next = node.count[c] == 0 ? static_cast<const void*>(nodes + node.child[c])
                                          : static_cast<const void*>(triangles + node.child[c]);
    __builtin_prefetch(next);
#else
    (void)node, (void)c, (void)nodes, (void)triangles;
#endif
}

/// A deferred child: its link as in TraceNode, and where the ray enters its box.
struct TraceStackEntry {
    std::int32_t child, count;
    float tnear;
};

/// A hit: its distance t, the index of the reference (into the trace copy's triangles) and the
/// barycentrics u, v of the triangle's corners 1 and 2.
struct RefHit {
    float t;
    std::int32_t ref;
    float u, v;
};

/// The traversal of one ray through nodes [0, …) from the root node 0, as a state machine that advances one
/// node or one leaf per step(), so that a CPU thread can interleave several rays and overlap their memory
/// latencies (cpu/trace.cpp); traverse() below runs one ray to the end. `AnyHit` stops at the first hit within
/// [tmin, tmax]; otherwise the interval shrinks to the nearest hit found so far, and deferred children beyond
/// it are skipped. When `done`, `found` says whether anything was hit and `hit` holds the nearest hit (any
/// hit under `AnyHit`).
template <bool AnyHit>
struct RayTraversal {
    TraceRay ray;
    TraceStackEntry* stack;  ///< TraceCopy::stack_size entries, owned by the caller
    std::int32_t child, count;
    int top;
    float tmax;
    bool found, done;
    RefHit hit;

    TRBVH_HD void start(const TraceRay& r, TraceStackEntry* s) {
        ray = r;
        stack = s;
        child = 0;
        count = 0;
        top = 0;
        tmax = r.tmax;
        found = false;
        done = false;
    }

    TRBVH_HD void step(const TraceNode* nodes, const Triangle* triangles) {
        if (count == 0) {
            const TraceNode& node = nodes[child];
            prefetch_child(node, 0, nodes, triangles);
            prefetch_child(node, 1, nodes, triangles);
            float tnear[2];
            const int hits = child_slab_tests(node, ray, tmax, tnear);
            if (hits == 0) return pop();
            // Nearer child first. Which one that is, and whether the other is deferred, are selected rather
            // than branched on: such branches follow the rays' random directions and mispredict.
            const int both = hits == 3;
            const int first = both ? (tnear[1] < tnear[0] ? 1 : 0) : hits >> 1;
            const int second = first ^ 1;
            stack[top] = {node.child[second], node.count[second], tnear[second]};  // kept only if both
            top += both;
            child = node.child[first];
            count = node.count[first];
            return;
        }
        for (std::int32_t ref = child; ref < child + count; ++ref) {
            float t, u, v;
            if (!intersect_triangle(triangles[ref], ray, tmax, t, u, v)) continue;
            hit = {t, ref, u, v};
            found = true;
            if (AnyHit) {
                done = true;
                return;
            }
            tmax = t;
        }
        pop();
    }

private:
    /// Resumes at the next deferred child the ray can still reach before the nearest hit.
    TRBVH_HD void pop() {
        do {
            if (top == 0) {
                done = true;
                return;
            }
            --top;
        } while (stack[top].tnear > tmax);
        child = stack[top].child;
        count = stack[top].count;
    }
};

/// Traverses one ray to the end (see RayTraversal); returns whether anything was hit.
template <bool AnyHit>
TRBVH_HD bool traverse(const TraceNode* nodes, const Triangle* triangles, const TraceRay& ray, TraceStackEntry* stack,
                       RefHit& hit) {
    RayTraversal<AnyHit> walk;
    walk.start(ray, stack);
    while (!walk.done) walk.step(nodes, triangles);
    hit = walk.hit;
    return walk.found;
}

}  // namespace trbvh
