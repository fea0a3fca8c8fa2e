// Device instantiation of the ray queries of trbvh/core/traversal.hpp and intersect.hpp (Woop et al. 2013):
// one thread per ray prepares it and traverses the trace copy for the closest hit and for any hit, with a
// per-thread stack of the tree's depth, as a CUDA ray-query kernel would.
#include "trbvh/core/traversal.hpp"

constexpr int kStack = 64;

__global__ void trace_check(const trbvh::TraceNode* nodes, const trbvh::Triangle* triangles, const trbvh::Ray* rays,
                            trbvh::RefHit* hits, unsigned char* occluded, int n) {
    const int i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i >= n) return;
    trbvh::TraceStackEntry stack[kStack];
    trbvh::TraceRay ray;
    hits[i] = {0.0f, -1, 0.0f, 0.0f};
    occluded[i] = 0;
    if (!trbvh::prepare_ray(rays[i], ray)) return;
    trbvh::RefHit hit;
    if (trbvh::traverse<false>(nodes, triangles, ray, stack, hit)) hits[i] = hit;
    occluded[i] = trbvh::traverse<true>(nodes, triangles, ray, stack, hit);
}
