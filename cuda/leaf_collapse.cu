#include <cub/device/device_segmented_sort.cuh>

#include <cuda/atomic>

#include "bottom_up_walk.cuh"
#include "collapse_plan.cuh"
#include "cuda_check.hpp"
#include "device_scan.cuh"
#include "launch.cuh"
#include "leaf_collapse.cuh"
#include "stream.hpp"

namespace trbvh::cuda {

namespace {

/// Bottom-up: the collapse decision of every internal node (collapse_plan.cuh).
__global__ void collapse_plan(TreeView t, SahParams sah, std::uint32_t* arrivals, CollapsePlan plan) {
    const std::int32_t k = blockIdx.x * blockDim.x + threadIdx.x;
    if (k >= t.m) return;
    for (std::int32_t p = t.parent[t.m - 1 + k]; p >= 0; p = t.parent[p]) {
        if (!second_arrival(arrivals, p)) return;
        plan_collapse(t, p, t.area[p], sah, plan);
    }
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

struct EmitArgs {
    TreeView t;
    const std::int32_t* final_size;
    std::int32_t num_final;
    Aabb* box;
    std::int32_t* left;  ///< also the mailbox: the intermediate node of final node i, -1 until handed over
    std::int32_t* right;
    std::int32_t* prim_start;
    std::int32_t* prim_count;
    std::int32_t* gathered;
    std::int32_t* freed;  ///< slots that merged repeats leave empty per node; null without repeats
    LargeLeaves large;
    std::int32_t* next_index;  ///< the first index no warp has claimed yet, 0 at launch
};

using Mailbox = ::cuda::atomic_ref<std::int32_t, ::cuda::thread_scope_device>;

/// A final leaf: its references, sorted with repeats merged (large ones are sorted later by CUB).
__device__ void emit_leaf(const EmitArgs& a, std::int32_t i, std::int32_t v, std::int32_t start) {
    a.left[i] = a.right[i] = -1;
    const std::int32_t n = a.t.count[v];
    std::int32_t* out = a.gathered + start;
    if (n > kThreadSortMax) {
        std::int32_t k = 0;
        for_each_leaf(a.t, v, [&](std::int32_t prim) { out[k++] = prim; });
        const std::int32_t j = atomicAdd(a.large.count, 1);
        a.large.node[j] = i;
        a.large.begin[j] = start;
        a.large.end[j] = start + n;
        a.prim_count[i] = n;
        if (a.freed) a.freed[i] = 0;
        return;
    }
    std::int32_t buf[kThreadSortMax];
    std::int32_t k = 0;
    for_each_leaf(a.t, v, [&](std::int32_t prim) { buf[k++] = prim; });
    for (std::int32_t b = 1; b < n; ++b) {
        const std::int32_t prim = buf[b];
        std::int32_t j = b;
        for (; j > 0 && buf[j - 1] > prim; --j) buf[j] = buf[j - 1];
        buf[j] = prim;
    }
    std::int32_t unique = 0;
    for (std::int32_t j = 0; j < n; ++j)
        if (j == 0 || buf[j] != buf[j - 1]) out[unique++] = buf[j];
    a.prim_count[i] = unique;
    if (a.freed) a.freed[i] = n - unique;
}

/// Emits final node i once its parent has handed it intermediate node v through the mailbox.
__device__ void emit_node(const EmitArgs& a, std::int32_t i) {
    std::int32_t v = 0, start = 0;
    if (i == 0) {
        a.prim_start[0] = 0;
    } else {
        Mailbox mailbox(a.left[i]);
        while ((v = mailbox.load(::cuda::memory_order_acquire)) < 0) {
        }
        start = a.prim_start[i];
    }
    a.box[i] = a.t.box[v];
    if (final_size_of(a.t, a.final_size, v) == 1) {
        emit_leaf(a, i, v, start);
        return;
    }
    const std::int32_t l = a.t.left[v], r = a.t.right[v];
    const std::int32_t li = i + 1, ri = li + final_size_of(a.t, a.final_size, l);
    a.left[i] = li;
    a.right[i] = ri;
    a.prim_count[i] = 0;
    if (a.freed) a.freed[i] = 0;
    a.prim_start[li] = start;
    a.prim_start[ri] = start + a.t.count[l];
    Mailbox(a.left[li]).store(l, ::cuda::memory_order_release);
    Mailbox(a.left[ri]).store(r, ::cuda::memory_order_release);
}

/// Emits the final nodes in pre-order. Each warp claims the next 32 indices from a counter, so indices are
/// claimed in increasing order and only by threads already running; a node's parent has a smaller index, so
/// the smallest index claimed and not yet emitted can always proceed, however many blocks are resident.
__global__ void emit_tree(EmitArgs a) {
    constexpr std::int32_t kWarpSize = 32;
    const std::int32_t lane = static_cast<std::int32_t>(threadIdx.x) % kWarpSize;
    for (;;) {
        std::int32_t base = 0;
        if (lane == 0) base = atomicAdd(a.next_index, kWarpSize);
        base = __shfl_sync(0xffffffffu, base, 0);
        if (base >= a.num_final) return;
        if (base + lane < a.num_final) emit_node(a, base + lane);
    }
}

/// Merges the repeats of one large leaf, sorted by CUB into `sorted`, back into its range of `gathered`.
__global__ void merge_large_leaves(std::int32_t capacity, LargeLeaves large, const std::int32_t* sorted,
                                   std::int32_t* gathered, std::int32_t* prim_count, std::int32_t* freed) {
    const std::int32_t j = blockIdx.x * blockDim.x + threadIdx.x;
    if (j >= capacity || j >= *large.count) return;
    const std::int32_t b = large.begin[j], e = large.end[j];
    std::int32_t unique = 0;
    for (std::int32_t k = b; k < e; ++k)
        if (k == b || sorted[k] != sorted[k - 1]) gathered[b + unique++] = sorted[k];
    prim_count[large.node[j]] = unique;
    if (freed) freed[large.node[j]] = (e - b) - unique;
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

/// Blocks of emit_tree that fit on the device at once: more would only claim indices after these.
unsigned resident_emit_blocks() {
    static const unsigned blocks = [] {
        int device = 0, sms = 0, per_sm = 0;
        check(cudaGetDevice(&device), "cudaGetDevice");
        check(cudaDeviceGetAttribute(&sms, cudaDevAttrMultiProcessorCount, device), "cudaDeviceGetAttribute");
        check(cudaOccupancyMaxActiveBlocksPerMultiprocessor(&per_sm, emit_tree, kBlockSize, 0),
              "cudaOccupancyMaxActiveBlocksPerMultiprocessor");
        return static_cast<unsigned>(sms * per_sm);
    }();
    return blocks;
}

void sort_large_leaves(std::int32_t capacity, const LargeLeaves& large, std::int32_t m, DeviceBvh& out,
                       std::int32_t* gathered, std::int32_t* freed) {
    cudaStream_t s = backend_stream();
    DeviceBuffer<std::int32_t> sorted(m, "sorted large leaves");
    std::size_t bytes = 0;
    check(cub::DeviceSegmentedSort::SortKeys(nullptr, bytes, gathered, sorted.data(), m, capacity, large.begin,
                                             large.end, s),
          "cub::DeviceSegmentedSort");
    DeviceBuffer<unsigned char> temp(bytes, "segmented sort temporaries");
    check(cub::DeviceSegmentedSort::SortKeys(temp.data(), bytes, gathered, sorted.data(), m, capacity, large.begin,
                                             large.end, s),
          "cub::DeviceSegmentedSort");
    merge_large_leaves<<<blocks_for(capacity), kBlockSize, 0, s>>>(capacity, large, sorted.data(), gathered,
                                                                   out.prim_count.data(), freed);
    check_launch("merge_large_leaves");
}

}  // namespace

void leaf_collapse(DeviceTree& tree, const SahParams& sah, bool may_repeat, const std::int32_t* planned_large_bound,
                   DeviceBvh& out, const std::function<void()>& after_first_sync) {
    const TreeView t = tree.view();
    const std::int32_t m = t.m;
    out.num_nodes = out.num_references = 0;
    if (m == 0) {
        after_first_sync();
        return;
    }
    cudaStream_t s = backend_stream();

    // Final subtree sizes take the place of the areas, which nothing reads afterwards.
    auto* final_size = reinterpret_cast<std::int32_t*>(tree.area.data());
    std::int32_t num_final = 1, large_bound = 0;
    {
        DeviceBuffer<std::int32_t> counters(planned_large_bound ? 0 : m, "collapse counters");  // bound, arrivals
        if (!planned_large_bound) {
            check(cudaMemsetAsync(counters.data(), 0, counters.bytes(), s), "collapse counters");
            collapse_plan<<<blocks_for(m), kBlockSize, 0, s>>>(
                t, sah, reinterpret_cast<std::uint32_t*>(counters.data() + 1), {final_size, counters.data()});
            check_launch("collapse_plan");
        }
        std::uint64_t* words = pinned_words() + kPinnedCollapse;
        check(cudaMemcpyAsync(words, planned_large_bound ? planned_large_bound : counters.data(), sizeof(std::int32_t),
                              cudaMemcpyDeviceToHost, s),
              "reading the collapse counts");
        if (m > 1)
            check(cudaMemcpyAsync(words + 1, final_size, sizeof(std::int32_t), cudaMemcpyDeviceToHost, s),
                  "reading the collapse counts");
        synchronize("reading the collapse counts");
        after_first_sync();
        large_bound = *reinterpret_cast<const std::int32_t*>(words);
        if (m > 1) num_final = *reinterpret_cast<const std::int32_t*>(words + 1);
    }
    tree.cost.reset();

    out.box = DeviceBuffer<Aabb>(num_final, "BVH boxes");
    out.left = DeviceBuffer<std::int32_t>(num_final, "BVH children");
    out.right = DeviceBuffer<std::int32_t>(num_final, "BVH children");
    out.prim_start = DeviceBuffer<std::int32_t>(num_final, "BVH reference ranges");
    out.prim_count = DeviceBuffer<std::int32_t>(num_final, "BVH reference ranges");
    out.num_nodes = static_cast<std::size_t>(num_final);
    DeviceBuffer<std::int32_t> gathered(m, "gathered references");
    DeviceBuffer<std::int32_t> freed(may_repeat ? num_final : 0, "merged slots");
    DeviceBuffer<std::int32_t> large_buf(1 + 3 * static_cast<std::size_t>(large_bound), "large leaves");
    const LargeLeaves large{large_buf.data(), large_buf.data() + 1, large_buf.data() + 1 + large_bound,
                            large_buf.data() + 1 + 2 * large_bound};
    check(cudaMemsetAsync(large_buf.data(), 0, large_buf.bytes(), s), "large leaves");
    DeviceBuffer<std::int32_t> next_index(1, "emitted node counter");
    check(cudaMemsetAsync(next_index.data(), 0, next_index.bytes(), s), "emitted node counter");
    check(cudaMemsetAsync(out.left.data(), 0xff, out.left.bytes(), s), "BVH children");
    const unsigned blocks = std::min(blocks_for(num_final), resident_emit_blocks());
    emit_tree<<<blocks, kBlockSize, 0, s>>>({t, final_size, num_final, out.box.data(), out.left.data(),
                                             out.right.data(), out.prim_start.data(), out.prim_count.data(),
                                             gathered.data(), freed.data(), large, next_index.data()});
    check_launch("emit_tree");
    if (large_bound > 0) sort_large_leaves(large_bound, large, m, out, gathered.data(), freed.data());

    out.num_references = static_cast<std::size_t>(m);
    if (!may_repeat) {  // every reference is another triangle: nothing merged, nothing to compact
        out.prim_ids = std::move(gathered);
        return;
    }
    DeviceBuffer<std::int32_t> freed_inclusive(num_final, "merged slot sums");
    inclusive_sum(freed.data(), freed_inclusive.data(), num_final);
    std::int32_t total_freed = 0;
    check(cudaMemcpyAsync(&total_freed, freed_inclusive.data() + (num_final - 1), sizeof(total_freed),
                          cudaMemcpyDeviceToHost, s),
          "reading the merged slots");
    synchronize("reading the merged slots");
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
