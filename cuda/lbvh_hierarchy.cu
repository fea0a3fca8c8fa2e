#include "cuda_check.hpp"
#include "launch.cuh"
#include "lbvh_hierarchy.cuh"
#include "stream.hpp"
#include "trbvh/core/karras_hierarchy.hpp"

namespace trbvh::cuda {

namespace {

__global__ void hierarchy_kernel(const std::uint64_t* codes, const std::int32_t* order, const Aabb* ref_box,
                                 const std::int32_t* ref_prim, TreeView t) {
    const std::int32_t i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i >= t.m) return;
    const std::int32_t ref = order[i];
    store_box(t.box + (t.m - 1 + i), load_box(ref_box + ref));
    t.leaf_prim[i] = ref_prim[ref];
    if (i == 0) t.parent[0] = -1;
    if (i >= t.m - 1) return;
    const KarrasNode node = karras_internal_node(codes, t.m, i);
    t.left[i] = node.left;
    t.right[i] = node.right;
    t.count[i] = node.count;
    t.parent[node.left] = i;
    t.parent[node.right] = i;
}

}  // namespace

void lbvh_hierarchy(const std::uint64_t* sorted_codes, const std::int32_t* sorted_refs, const Aabb* ref_box,
                    const std::int32_t* ref_prim, const TreeView& tree) {
    hierarchy_kernel<<<blocks_for(static_cast<std::size_t>(tree.m)), kBlockSize, 0, backend_stream()>>>(
        sorted_codes, sorted_refs, ref_box, ref_prim, tree);
    check_launch("lbvh_hierarchy");
}

}  // namespace trbvh::cuda
