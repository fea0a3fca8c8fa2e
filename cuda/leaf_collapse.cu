#include <cub/device/device_scan.cuh>
#include <cub/device/device_segmented_sort.cuh>

#include "bottom_up_walk.cuh"
#include "cuda_check.hpp"
#include "launch.cuh"
#include "leaf_collapse.cuh"
#include "stream.hpp"

namespace trbvh::cuda {

namespace {

/// Leaves of up to this many references are gathered, sorted and merged by one thread in registers;
/// larger ones go through CUB's segmented sort.
constexpr std::int32_t kThreadSortMax = 32;

/// Bottom-up: whether Eq. 2 picks the leaf case at each node, and the size of each node's final subtree.
__global__ void collapse_plan(TreeView t, SahParams sah, std::uint32_t* arrivals, std::uint8_t* collapse,
                              std::int32_t* final_size) {
    const std::int32_t k = blockIdx.x * blockDim.x + threadIdx.x;
    if (k >= t.m) return;
    const std::int32_t leaf = t.m - 1 + k;
    collapse[leaf] = 1;
    final_size[leaf] = 1;
    for (std::int32_t p = t.parent[leaf]; p >= 0; p = t.parent[p]) {
        if (!second_arrival(arrivals, p)) return;
        const std::int32_t l = t.left[p], r = t.right[p];
        const bool as_leaf = prefers_leaf(sah, t.area[p], t.count[p], t.cost[l], t.cost[r]);
        collapse[p] = as_leaf;
        final_size[p] = as_leaf ? 1 : 1 + final_size[l] + final_size[r];
    }
}

/// Pre-order index and reference offset of every node that becomes a final node (no ancestor collapses):
/// walking up, a right child adds its left sibling's final subtree (and references) to both.
__global__ void preorder_positions(TreeView t, const std::uint8_t* collapse, const std::int32_t* final_size,
                                   std::int32_t* source, std::int32_t* prim_start) {
    const std::int32_t v = blockIdx.x * blockDim.x + threadIdx.x;
    if (v >= t.num_nodes()) return;
    std::int32_t index = 0, refs = 0;
    for (std::int32_t c = v; c != 0;) {
        const std::int32_t p = t.parent[c];
        if (collapse[p]) return;
        const std::int32_t l = t.left[p];
        if (c == l) {
            index += 1;
        } else {
            index += 1 + final_size[l];
            refs += t.count[l];
        }
        c = p;
    }
    source[index] = v;
    prim_start[index] = refs;
}

/// Visits the leaves of the subtree under `root` left to right without a stack (parent links lead back).
template <class Visit>
__device__ void for_each_leaf(const TreeView& t, std::int32_t root, Visit visit) {
    std::int32_t c = root;
    while (true) {
        while (!t.is_leaf(c)) c = t.left[c];
        visit(t.leaf_prim[c - (t.m - 1)]);
        while (c != root && t.right[t.parent[c]] == c) c = t.parent[c];
        if (c == root) return;
        c = t.right[t.parent[c]];
    }
}

struct LargeLeaves {
    std::int32_t* count;
    std::int32_t* node;   ///< final node of each large leaf
    std::int32_t* begin;  ///< its range in `gathered`
    std::int32_t* end;
};

/// Writes final node i: its box and children, and for a leaf its references (sorted, repeats merged, when
/// small enough). `freed[i]` is the number of slots merging left empty in node i's range.
__global__ void emit_nodes(TreeView t, std::int32_t num_final, const std::int32_t* source,
                           const std::uint8_t* collapse, const std::int32_t* final_size, Aabb* box, std::int32_t* left,
                           std::int32_t* right, const std::int32_t* prim_start, std::int32_t* prim_count,
                           std::int32_t* gathered, std::int32_t* freed, LargeLeaves large) {
    const std::int32_t i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i >= num_final) return;
    const std::int32_t v = source[i];
    box[i] = t.box[v];
    if (!collapse[v]) {
        left[i] = i + 1;
        right[i] = i + 1 + final_size[t.left[v]];
        prim_count[i] = 0;
        freed[i] = 0;
        return;
    }
    left[i] = right[i] = -1;
    const std::int32_t start = prim_start[i], n = t.count[v];
    std::int32_t* out = gathered + start;
    if (n > kThreadSortMax) {
        std::int32_t k = 0;
        for_each_leaf(t, v, [&](std::int32_t prim) { out[k++] = prim; });
        const std::int32_t j = atomicAdd(large.count, 1);
        large.node[j] = i;
        large.begin[j] = start;
        large.end[j] = start + n;
        prim_count[i] = n;
        freed[i] = 0;
        return;
    }
    std::int32_t buf[kThreadSortMax];
    std::int32_t k = 0;
    for_each_leaf(t, v, [&](std::int32_t prim) { buf[k++] = prim; });
    for (std::int32_t a = 1; a < n; ++a) {
        const std::int32_t prim = buf[a];
        std::int32_t j = a;
        for (; j > 0 && buf[j - 1] > prim; --j) buf[j] = buf[j - 1];
        buf[j] = prim;
    }
    std::int32_t unique = 0;
    for (std::int32_t j = 0; j < n; ++j)
        if (j == 0 || buf[j] != buf[j - 1]) out[unique++] = buf[j];
    prim_count[i] = unique;
    freed[i] = n - unique;
}

/// Merges the repeats of one large leaf, sorted by CUB into `sorted`, back into its range of `gathered`.
__global__ void merge_large_leaves(std::int32_t num_large, LargeLeaves large, const std::int32_t* sorted,
                                   std::int32_t* gathered, std::int32_t* prim_count, std::int32_t* freed) {
    const std::int32_t j = blockIdx.x * blockDim.x + threadIdx.x;
    if (j >= num_large) return;
    const std::int32_t b = large.begin[j], e = large.end[j];
    std::int32_t unique = 0;
    for (std::int32_t k = b; k < e; ++k)
        if (k == b || sorted[k] != sorted[k - 1]) gathered[b + unique++] = sorted[k];
    prim_count[large.node[j]] = unique;
    freed[large.node[j]] = (e - b) - unique;
}

/// Moves every range left by the slots freed before it (a node's subtree follows it in pre-order).
__global__ void compact_ranges(std::int32_t num_final, const std::int32_t* freed_inclusive, const std::int32_t* freed,
                               const std::int32_t* left, const std::int32_t* gathered, std::int32_t* prim_start,
                               const std::int32_t* prim_count, std::int32_t* prim_ids) {
    const std::int32_t i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i >= num_final) return;
    const std::int32_t old_start = prim_start[i];
    const std::int32_t new_start = old_start - (freed_inclusive[i] - freed[i]);
    prim_start[i] = new_start;
    if (left[i] < 0)
        for (std::int32_t k = 0; k < prim_count[i]; ++k) prim_ids[new_start + k] = gathered[old_start + k];
}

template <class T>
T read_one(const T* device_value, const char* what) {
    T v;
    check(cudaMemcpyAsync(&v, device_value, sizeof(T), cudaMemcpyDeviceToHost, backend_stream()), what);
    synchronize(what);
    return v;
}

void inclusive_sum(const std::int32_t* in, std::int32_t* out, std::int32_t n) {
    std::size_t bytes = 0;
    check(cub::DeviceScan::InclusiveSum(nullptr, bytes, in, out, n, backend_stream()), "cub::DeviceScan");
    DeviceBuffer<unsigned char> temp(bytes, "scan temporaries");
    check(cub::DeviceScan::InclusiveSum(temp.data(), bytes, in, out, n, backend_stream()), "cub::DeviceScan");
}

}  // namespace

void leaf_collapse(DeviceTree& tree, const SahParams& sah, DeviceBvh& out) {
    const TreeView t = tree.view();
    const std::int32_t m = t.m;
    out.num_nodes = out.num_references = 0;
    if (m == 0) return;
    cudaStream_t s = backend_stream();
    const std::size_t nodes = static_cast<std::size_t>(t.num_nodes());

    DeviceBuffer<std::uint8_t> collapse(nodes, "collapse flags");
    DeviceBuffer<std::int32_t> final_size(nodes, "final subtree sizes");
    {
        DeviceBuffer<std::uint32_t> arrivals(m > 1 ? m - 1 : 1, "collapse counters");
        check(cudaMemsetAsync(arrivals.data(), 0, arrivals.bytes(), s), "collapse counters");
        collapse_plan<<<blocks_for(m), kBlockSize, 0, s>>>(t, sah, arrivals.data(), collapse.data(), final_size.data());
        check_launch("collapse_plan");
    }
    const std::int32_t num_final = read_one(final_size.data(), "reading the final node count");
    tree.area.reset();
    tree.cost.reset();

    out.box = DeviceBuffer<Aabb>(num_final, "BVH boxes");
    out.left = DeviceBuffer<std::int32_t>(num_final, "BVH children");
    out.right = DeviceBuffer<std::int32_t>(num_final, "BVH children");
    out.prim_start = DeviceBuffer<std::int32_t>(num_final, "BVH reference ranges");
    out.prim_count = DeviceBuffer<std::int32_t>(num_final, "BVH reference ranges");
    out.num_nodes = static_cast<std::size_t>(num_final);
    DeviceBuffer<std::int32_t> source(num_final, "collapse sources");
    preorder_positions<<<blocks_for(nodes), kBlockSize, 0, s>>>(t, collapse.data(), final_size.data(), source.data(),
                                                                out.prim_start.data());
    check_launch("preorder_positions");

    DeviceBuffer<std::int32_t> gathered(m, "gathered references");
    DeviceBuffer<std::int32_t> freed(num_final, "merged slots");
    const std::int32_t max_large = m / (kThreadSortMax + 1) + 1;
    DeviceBuffer<std::int32_t> large_buf(3 * static_cast<std::size_t>(max_large) + 1, "large leaves");
    LargeLeaves large{large_buf.data(), large_buf.data() + 1, large_buf.data() + 1 + max_large,
                      large_buf.data() + 1 + 2 * max_large};
    check(cudaMemsetAsync(large.count, 0, sizeof(std::int32_t), s), "large leaves");
    emit_nodes<<<blocks_for(num_final), kBlockSize, 0, s>>>(
        t, num_final, source.data(), collapse.data(), final_size.data(), out.box.data(), out.left.data(),
        out.right.data(), out.prim_start.data(), out.prim_count.data(), gathered.data(), freed.data(), large);
    check_launch("emit_nodes");

    const std::int32_t num_large = read_one(large.count, "reading the large leaf count");
    if (num_large > 0) {
        DeviceBuffer<std::int32_t> sorted(m, "sorted large leaves");
        std::size_t bytes = 0;
        check(cub::DeviceSegmentedSort::SortKeys(nullptr, bytes, gathered.data(), sorted.data(), m, num_large,
                                                 large.begin, large.end, s),
              "cub::DeviceSegmentedSort");
        DeviceBuffer<unsigned char> temp(bytes, "segmented sort temporaries");
        check(cub::DeviceSegmentedSort::SortKeys(temp.data(), bytes, gathered.data(), sorted.data(), m, num_large,
                                                 large.begin, large.end, s),
              "cub::DeviceSegmentedSort");
        merge_large_leaves<<<blocks_for(num_large), kBlockSize, 0, s>>>(num_large, large, sorted.data(),
                                                                        gathered.data(), out.prim_count.data(),
                                                                        freed.data());
        check_launch("merge_large_leaves");
    }

    DeviceBuffer<std::int32_t> freed_inclusive(num_final, "merged slot sums");
    inclusive_sum(freed.data(), freed_inclusive.data(), num_final);
    const std::int32_t total_freed = read_one(freed_inclusive.data() + (num_final - 1), "reading the merged slots");
    out.num_references = static_cast<std::size_t>(m - total_freed);
    if (total_freed == 0) {
        out.prim_ids = std::move(gathered);
        return;
    }
    out.prim_ids = DeviceBuffer<std::int32_t>(out.num_references, "BVH triangle ids");
    compact_ranges<<<blocks_for(num_final), kBlockSize, 0, s>>>(num_final, freed_inclusive.data(), freed.data(),
                                                                out.left.data(), gathered.data(), out.prim_start.data(),
                                                                out.prim_count.data(), out.prim_ids.data());
    check_launch("compact_ranges");
}

}  // namespace trbvh::cuda
