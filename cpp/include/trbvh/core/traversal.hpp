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

/// The ray's constants of the slab tests, made once per ray: the offsets into TraceNode::bounds of the planes
/// it enters through on each axis and, on x86 hosts, SSE vectors of origin and inverse direction laid out as
/// the lanes of child_slab_tests.
struct SlabRay {
    int enter[3];  ///< 4·axis + 2·TraceRay::enter_hi[axis]; the exit plane is at enter ^ 2
#if defined(TRBVH_SSE_SLABS)
    __m128 origin[3];   ///< origin[axis] in every lane
    __m128 inverse[3];  ///< [1/dir, 1/dir, far-padded 1/dir, far-padded 1/dir] of the axis
    __m128 tmin;
#endif
};

TRBVH_HD SlabRay slab_ray(const TraceRay& ray) {
    SlabRay s;
    s.enter[0] = 2 * ray.enter_hi[0];
    s.enter[1] = 4 + 2 * ray.enter_hi[1];
    s.enter[2] = 8 + 2 * ray.enter_hi[2];
#if defined(TRBVH_SSE_SLABS)
    const float o[3] = {ray.origin.x, ray.origin.y, ray.origin.z};
    const float near[3] = {ray.inv_dir.x, ray.inv_dir.y, ray.inv_dir.z};
    const float far[3] = {ray.inv_dir_far.x, ray.inv_dir_far.y, ray.inv_dir_far.z};
    for (int a = 0; a < 3; ++a) {
        s.origin[a] = _mm_set1_ps(o[a]);
        s.inverse[a] = _mm_setr_ps(near[a], near[a], far[a], far[a]);
    }
    s.tmin = _mm_set1_ps(ray.tmin);
#endif
    return s;
}

/// The slab tests of both children of `node` (core/intersect.hpp): bit c of the result says whether the ray
/// meets child c's box within [tmin, tmax], and tnear[c] where it enters. On x86 hosts the two tests run
/// side by side in SSE lanes [enter 0, enter 1, leave 0, leave 1]; maxps/minps return their second operand
/// for a NaN just as fmax_hd/fmin_hd do, so both paths give the same answer bit for bit.
TRBVH_HD int child_slab_tests(const TraceNode& node, const TraceRay& ray, const SlabRay& slabs, float tmax,
                              float tnear[2]) {
    const float* b = node.bounds;
#if defined(TRBVH_SSE_SLABS)
    (void)ray;
    __m128 t[3];
    for (int a = 0; a < 3; ++a) {
        const float* enter = b + slabs.enter[a];
        const float* leave = b + (slabs.enter[a] ^ 2);
        const __m128 planes = _mm_loadh_pi(_mm_loadl_pi(_mm_setzero_ps(), reinterpret_cast<const __m64*>(enter)),
                                           reinterpret_cast<const __m64*>(leave));
        t[a] = _mm_mul_ps(_mm_sub_ps(planes, slabs.origin[a]), slabs.inverse[a]);
    }
    const __m128 enter = _mm_max_ps(t[0], _mm_max_ps(t[1], _mm_max_ps(t[2], slabs.tmin)));
    __m128 leave = _mm_min_ps(t[0], _mm_min_ps(t[1], _mm_min_ps(t[2], _mm_set1_ps(tmax))));
    leave = _mm_movehl_ps(leave, leave);
    tnear[0] = _mm_cvtss_f32(enter);
    tnear[1] = _mm_cvtss_f32(_mm_shuffle_ps(enter, enter, _MM_SHUFFLE(1, 1, 1, 1)));
    return _mm_movemask_ps(_mm_cmple_ps(enter, leave)) & 3;
#else
    const int ex = slabs.enter[0], ey = slabs.enter[1], ez = slabs.enter[2];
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
    SlabRay slabs;
    TraceStackEntry* stack;  ///< TraceCopy::stack_size entries, owned by the caller
    std::int32_t child, count;
    int top;
    float tmax;
    bool found, done;
    RefHit hit;

    TRBVH_HD void start(const TraceRay& r, TraceStackEntry* s) {
        ray = r;
        slabs = slab_ray(r);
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
            const int hits = child_slab_tests(node, ray, slabs, tmax, tnear);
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
