#include <cub/device/device_segmented_sort.cuh>

#include <cuda/atomic>

#include "bottom_up_walk.cuh"
#include "collapse_plan.cuh"
#include "cuda_check.hpp"
#include "cuda_warp.cuh"
#include "device_scan.cuh"
#include "launch.cuh"
#include "leaf_collapse.cuh"
#include "stream.hpp"

namespace trbvh::cuda {

namespace {

/// Bottom-up: the collapse decision of every internal node (collapse_plan.cuh), once the tree and its C(n)
/// are final. Thread k walks up from leaf k carrying the C(n) and final size of the node it comes from; a
/// parent's children, parent, N and area are read before its counter, only the sibling's size after it.
__global__ void collapse_plan(TreeView t, SahParams sah, std::uint32_t* arrivals, CollapsePlan plan) {
    const std::int32_t k = blockIdx.x * blockDim.x + threadIdx.x;
    if (k >= t.m) return;
    std::int32_t node = t.m - 1 + k, size = 1;
    float cost = t.cost[node];
    for (std::int32_t p = t.parent[node]; p >= 0;) {
        const std::int32_t l = t.left[p], r = t.right[p], up = t.parent[p], count = t.count[p];
        const float area = t.area[p], own_cost = t.cost[p];
        const bool from_left = l == node;
        const std::int32_t sibling = from_left ? r : l;
        const float sibling_cost = t.cost[sibling];
        if (!second_arrival(arrivals, p)) return;
        const std::int32_t sibling_size = final_size_of(t, plan.final_size, sibling);
        const bool as_leaf = from_left ? prefers_leaf(sah, area, count, cost, sibling_cost)
                                       : prefers_leaf(sah, area, count, sibling_cost, cost);
        size = as_leaf ? 1 : 1 + size + sibling_size;  // final sizes add up in either order
        plan.final_size[p] = size;
        if (as_leaf && count > kThreadSortMax) atomicAdd(plan.large_bound, 1);
        node = p;
        cost = own_cost;
        p = up;
    }
}

/// Writes the triangles of the n references under intermediate node v to ids, in no particular order (the
/// leaf sorts them). Depth first, one dependent load per internal node: finished leaves are filed from the
/// front, the right subtrees still to visit stacked at the back; the two never meet, as each stacked subtree
/// holds a leaf not yet filed.
__device__ void gather(const TreeView& t, std::int32_t v, std::int32_t n, std::int32_t* ids) {
    std::int32_t filed = 0, top = n;
    for (std::int32_t c = v;;) {
        while (!t.is_leaf(c)) {
            ids[--top] = t.right[c];
            c = t.left[c];
        }
        ids[filed++] = c;
        if (top == n) break;
        c = ids[top++];
    }
    for (std::int32_t k = 0; k < n; ++k) ids[k] = t.leaf_prim[ids[k] - (t.m - 1)];
}

struct LargeLeaves {
    std::int32_t* count;
    std::int32_t* node;   ///< final node of each large leaf
    std::int32_t* begin;  ///< its range in the slots
    std::int32_t* end;
};

/// A final node to emit: its index, intermediate node, reference offset and depth. The right children wait
/// in a queue; `node` is -1 until the entry is filled.
struct Pending {
    std::int32_t index, node, start, depth;
};

struct EmitArgs {
    TreeView t;
    const std::int32_t* final_size;
    Aabb* box;
    std::int32_t* left;
    std::int32_t* right;
    std::int32_t* prim_start;
    std::int32_t* prim_count;
    /// One slot per reference, where each final leaf's triangles go. In a tree numbered by leaf ranges this
    /// is t.leaf_prim itself (`in_place`): a leaf's references are the leaves from its offset on.
    std::int32_t* slots;
    bool in_place;
    std::int32_t* freed;  ///< slots that merged repeats leave empty per node; null without repeats
    LargeLeaves large;
    std::int32_t num_final;
    Pending* queue;               ///< right children of the nodes above small subtrees, in the order pushed
    std::int32_t queue_capacity;  ///< (num_final - 1) / 2 + 1, more than the nodes that push
    std::int32_t* claimed;        ///< queue entries claimed by lanes so far, 0 at launch
    std::int32_t* pushed;         ///< queue entries pushed so far, 0 at launch
    std::int32_t* emitted;        ///< final nodes emitted so far, 0 at launch
    std::int32_t* depth;          ///< the tree's depth, 0 at launch
};

using QueueFlag = ::cuda::atomic_ref<std::int32_t, ::cuda::thread_scope_device>;

/// Final leaf i of intermediate node v: its references, sorted with repeats merged (large ones are sorted
/// later by CUB).
__device__ void emit_leaf(const EmitArgs& a, std::int32_t i, std::int32_t v, std::int32_t start) {
    a.left[i] = a.right[i] = -1;
    const std::int32_t n = a.t.count[v];
    std::int32_t* out = a.slots + start;
    if (n > kThreadSortMax) {
        if (!a.in_place) gather(a.t, v, n, out);
        const std::int32_t j = atomicAdd(a.large.count, 1);
        a.large.node[j] = i;
        a.large.begin[j] = start;
        a.large.end[j] = start + n;
        a.prim_count[i] = n;
        if (a.freed) a.freed[i] = 0;
        return;
    }
    std::int32_t buf[kThreadSortMax];
    if (a.in_place)
        for (std::int32_t k = 0; k < n; ++k) buf[k] = out[k];
    else
        gather(a.t, v, n, buf);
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

/// Backoff of a warp that found nothing to do, in ns (__nanosleep sleeps up to twice as long).
constexpr unsigned kFirstSleep = 32, kLongestSleep = 512;

/// The lanes below this one in the warp.
__device__ __forceinline__ unsigned lanes_below() {
    unsigned mask;
    asm("mov.u32 %0, %%lanemask_lt;" : "=r"(mask));
    return mask;
}

/// One queue index per lane in `want` (one atomic for the warp), in lane order from `*counter` on.
__device__ std::int32_t take_indices(std::int32_t* counter, unsigned want) {
    const int leader = __ffs(want) - 1;
    std::int32_t base = 0;
    if (static_cast<int>(threadIdx.x % kWarpWidth) == leader) base = atomicAdd(counter, __popc(want));
    base = __shfl_sync(kFullMask, base, leader);
    return base + __popc(want & lanes_below());
}

/// Final subtrees of up to this many nodes are emitted whole by one lane; a stack of its pending right
/// children then never holds more than (kLaneSubtree - 1) / 2 of them.
constexpr std::int32_t kLaneSubtree = 31;

/// Writes final node `p` (of intermediate node p.node) and returns its final size; for an internal node
/// also its children's entries.
__device__ std::int32_t emit_node(const EmitArgs& a, const Pending& p, Pending& left, Pending& right) {
    const std::int32_t i = p.index, v = p.node;
    a.box[i] = a.t.box[v];
    a.prim_start[i] = p.start;
    const std::int32_t size = final_size_of(a.t, a.final_size, v);
    if (size == 1) {
        emit_leaf(a, i, v, p.start);
        return 1;
    }
    const std::int32_t l = a.t.left[v];
    left = {i + 1, l, p.start, p.depth + 1};
    right = {i + 1 + final_size_of(a.t, a.final_size, l), a.t.right[v], p.start + a.t.count[l], p.depth + 1};
    a.left[i] = left.index;
    a.right[i] = right.index;
    a.prim_count[i] = 0;
    if (a.freed) a.freed[i] = 0;
    return size;
}

/// Emits the final subtree of `root` (at most kLaneSubtree nodes) depth first on this lane; returns the
/// deepest node's depth.
__device__ std::int32_t emit_subtree(const EmitArgs& a, Pending node) {
    Pending stack[(kLaneSubtree - 1) / 2];
    std::int32_t top = 0, deepest = node.depth;
    for (;;) {
        deepest = max(deepest, node.depth);
        Pending left, right;
        if (emit_node(a, node, left, right) > 1) {
            stack[top++] = right;
            node = left;
        } else if (top > 0) {
            node = stack[--top];
        } else {
            return deepest;
        }
    }
}

/// Emits the final nodes at their pre-order positions, top-down (each node's index, reference offset and
/// depth follow from its parent's). A lane holding a node of a final subtree of at most kLaneSubtree nodes
/// emits that subtree whole; above them it emits the node, goes on to the left child and pushes the right
/// child onto a queue. A lane with nothing to do takes the next queue entry and waits until it is filled,
/// or until every node is emitted (a count the warps add to): the entries are filled in the order taken,
/// and only lanes that hold nodes, which never wait, fill them, so no lane waits on a lane that waits: no
/// deadlock, however many blocks are resident. Each node's values come from its parent alone, so the
/// order in which lanes get to nodes changes no output. A warp's lanes go round together, with one atomic
/// per warp and round for the entries taken, one for those pushed and one for the nodes emitted.
__global__ void emit_tree(EmitArgs a) {
    const bool first_lane = blockIdx.x == 0 && threadIdx.x == 0;
    Pending own{0, first_lane ? 0 : -1, 0, 0};  // the root starts on the grid's first lane
    std::int32_t waiting_on = -1;               // the queue entry this lane waits for
    bool done = false;
    std::int32_t deepest = 0;
    for (unsigned sleep_ns = 0;;) {
        const bool idle = !done && own.node < 0 && waiting_on < 0;
        const unsigned want = __ballot_sync(kFullMask, idle);
        if (want != 0u) {
            const std::int32_t e = take_indices(a.claimed, want);
            if (idle) {
                done = e >= a.queue_capacity;
                waiting_on = done ? -1 : e;
            }
        }
        bool got = false;
        if (waiting_on >= 0) {
            Pending& entry = a.queue[waiting_on];
            const std::int32_t node = QueueFlag(entry.node).load(::cuda::memory_order_relaxed);
            if (node >= 0) {
                ::cuda::atomic_thread_fence(::cuda::memory_order_acquire, ::cuda::thread_scope_device);
                own = {entry.index, node, entry.start, entry.depth};
                waiting_on = -1;
                got = true;
            } else if (QueueFlag(*a.emitted).load(::cuda::memory_order_relaxed) == a.num_final) {
                waiting_on = -1;
                done = true;
            }
        }
        const bool emits = own.node >= 0;
        std::int32_t emitted = 0;
        Pending right{};
        bool push = false;
        if (emits) {
            deepest = max(deepest, own.depth);
            if (final_size_of(a.t, a.final_size, own.node) <= kLaneSubtree) {
                emitted = final_size_of(a.t, a.final_size, own.node);
                deepest = max(deepest, emit_subtree(a, own));
                own.node = -1;
            } else {
                Pending left;
                emit_node(a, own, left, right);
                emitted = 1;
                own = left;
                push = true;
            }
        }
        const unsigned pushes = __ballot_sync(kFullMask, push);
        if (pushes != 0u) {
            const std::int32_t e = take_indices(a.pushed, pushes);
            if (push) {
                Pending& entry = a.queue[e];
                entry.index = right.index;
                entry.start = right.start;
                entry.depth = right.depth;
                ::cuda::atomic_thread_fence(::cuda::memory_order_release, ::cuda::thread_scope_device);
                QueueFlag(entry.node).store(right.node, ::cuda::memory_order_relaxed);
            }
        }
        const std::int32_t warp_emitted = __reduce_add_sync(kFullMask, emitted);
        if (warp_emitted > 0 && threadIdx.x % kWarpWidth == 0) atomicAdd(a.emitted, warp_emitted);
        if (__all_sync(kFullMask, done)) break;
        if (__any_sync(kFullMask, emits || got)) {
            sleep_ns = 0;
        } else {
            sleep_ns = sleep_ns == 0 ? kFirstSleep : min(2 * sleep_ns, kLongestSleep);
            __nanosleep(sleep_ns);
        }
    }
    // Every internal node has a deeper leaf, so the deepest node is the depth (0 for a single leaf).
    deepest = __reduce_max_sync(kFullMask, deepest);
    if (threadIdx.x % kWarpWidth == 0) atomicMax(a.depth, deepest);
}

/// Merges the repeats of one large leaf, sorted by CUB into `sorted`, back into its range of `slots`.
__global__ void merge_large_leaves(std::int32_t capacity, LargeLeaves large, const std::int32_t* sorted,
                                   std::int32_t* slots, std::int32_t* prim_count, std::int32_t* freed) {
    const std::int32_t j = blockIdx.x * blockDim.x + threadIdx.x;
    if (j >= capacity || j >= *large.count) return;
    const std::int32_t b = large.begin[j], e = large.end[j];
    std::int32_t unique = 0;
    for (std::int32_t k = b; k < e; ++k)
        if (k == b || sorted[k] != sorted[k - 1]) slots[b + unique++] = sorted[k];
    prim_count[large.node[j]] = unique;
    if (freed) freed[large.node[j]] = (e - b) - unique;
}

/// Moves every range left by the slots freed before it (a node's subtree follows it in pre-order).
__global__ void compact_ranges(std::int32_t num_final, const std::int32_t* freed_inclusive, const std::int32_t* freed,
                               const std::int32_t* left, const std::int32_t* slots, std::int32_t* prim_start,
                               const std::int32_t* prim_count, std::int32_t* prim_ids) {
    const std::int32_t i = blockIdx.x * blockDim.x + threadIdx.x;
    if (i >= num_final) return;
    const std::int32_t old_start = prim_start[i];
    const std::int32_t new_start = old_start - (freed_inclusive[i] - freed[i]);
    prim_start[i] = new_start;
    if (left[i] < 0)
        for (std::int32_t k = 0; k < prim_count[i]; ++k) prim_ids[new_start + k] = slots[old_start + k];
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
                       std::int32_t* slots, std::int32_t* freed) {
    cudaStream_t s = backend_stream();
    DeviceBuffer<std::int32_t> sorted(m, "sorted large leaves");
    std::size_t bytes = 0;
    check(cub::DeviceSegmentedSort::SortKeys(nullptr, bytes, slots, sorted.data(), m, capacity, large.begin,
                                             large.end, s),
          "cub::DeviceSegmentedSort");
    DeviceBuffer<unsigned char> temp(bytes, "segmented sort temporaries");
    check(cub::DeviceSegmentedSort::SortKeys(temp.data(), bytes, slots, sorted.data(), m, capacity, large.begin,
                                             large.end, s),
          "cub::DeviceSegmentedSort");
    merge_large_leaves<<<blocks_for(capacity), kBlockSize, 0, s>>>(capacity, large, sorted.data(), slots,
                                                                   out.prim_count.data(), freed);
    check_launch("merge_large_leaves");
}

}  // namespace

void leaf_collapse(DeviceTree& tree, const SahParams& sah, bool may_repeat, bool numbered_by_ranges,
                   const std::int32_t* planned_large_bound,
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
    out.trace.depth = DeviceBuffer<std::int32_t>(1, "tree depth");
    // A tree numbered by leaf ranges: its leaves' triangles are sorted where they lie, and the tree's array
    // becomes the output's.
    const bool in_place = numbered_by_ranges;
    DeviceBuffer<std::int32_t> slots =
        in_place ? std::move(tree.leaf_prim) : DeviceBuffer<std::int32_t>(m, "gathered references");
    DeviceBuffer<std::int32_t> freed(may_repeat ? num_final : 0, "merged slots");
    DeviceBuffer<std::int32_t> large_buf(1 + 3 * static_cast<std::size_t>(large_bound), "large leaves");
    const LargeLeaves large{large_buf.data(), large_buf.data() + 1, large_buf.data() + 1 + large_bound,
                            large_buf.data() + 1 + 2 * large_bound};
    check(cudaMemsetAsync(large_buf.data(), 0, large_buf.bytes(), s), "large leaves");
    // A binary tree of num_final nodes has (num_final - 1) / 2 internal ones; only some of them push.
    const std::int32_t queue_capacity = (num_final - 1) / 2 + 1;
    DeviceBuffer<Pending> queue(queue_capacity, "collapse queue");
    check(cudaMemsetAsync(queue.data(), 0xff, queue.bytes(), s), "collapse queue");
    DeviceBuffer<std::int32_t> queue_counts(3, "collapse queue counts");  // claimed, pushed, emitted
    check(cudaMemsetAsync(queue_counts.data(), 0, queue_counts.bytes(), s), "collapse queue counts");
    check(cudaMemsetAsync(out.trace.depth.data(), 0, out.trace.depth.bytes(), s), "tree depth");
    const unsigned blocks = std::min(blocks_for(num_final), resident_emit_blocks());
    emit_tree<<<blocks, kBlockSize, 0, s>>>({t, final_size, out.box.data(), out.left.data(), out.right.data(),
                                             out.prim_start.data(), out.prim_count.data(), slots.data(), in_place,
                                             freed.data(), large, num_final, queue.data(), queue_capacity,
                                             queue_counts.data(), queue_counts.data() + 1, queue_counts.data() + 2,
                                             out.trace.depth.data()});
    check_launch("emit_tree");
    if (large_bound > 0) sort_large_leaves(large_bound, large, m, out, slots.data(), freed.data());

    out.num_references = static_cast<std::size_t>(m);
    if (!may_repeat) {  // every reference is another triangle: nothing merged, nothing to compact
        out.prim_ids = std::move(slots);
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
        out.prim_ids = std::move(slots);
        return;
    }
    out.prim_ids = DeviceBuffer<std::int32_t>(out.num_references, "BVH triangle ids");
    compact_ranges<<<blocks_for(num_final), kBlockSize, 0, s>>>(num_final, freed_inclusive.data(), freed.data(),
                                                                out.left.data(), slots.data(), out.prim_start.data(),
                                                                out.prim_count.data(), out.prim_ids.data());
    check_launch("compact_ranges");
}

}  // namespace trbvh::cuda
