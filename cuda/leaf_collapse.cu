#include <cub/device/device_segmented_sort.cuh>

#include <cstdint>

#include "collapse_plan.cuh"
#include "cuda_check.hpp"
#include "cuda_warp.cuh"
#include "device_scan.cuh"
#include "launch.cuh"
#include "leaf_collapse.cuh"
#include "stream.hpp"
#include "trbvh/core/leaf_ids.hpp"

namespace trbvh::cuda {

namespace {

/// Bottom-up: the collapse decision of every internal node (collapse_plan.cuh), once the tree and its C(n)
/// are final. Thread k walks up from leaf k carrying the C(n) and final size of the node it comes from; a
/// parent's children, parent, N, area and costs, final before the kernel, are read before the arrival. The
/// only value one walk hands the other is a final size, and it travels in the arrival itself: each node's
/// mailbox (0 until a walk arrives; a final size is at least 1) takes the arriving child's size by an
/// exchange, which gives the second walk its sibling's. Nothing else is shared, so the exchange needs no
/// memory order, and no fence waits for a walk's earlier writes.
__global__ void collapse_plan(TreeView t, SahParams sah, std::uint32_t* mailbox, CollapsePlan plan) {
    const std::int32_t k = blockIdx.x * blockDim.x + threadIdx.x;
    if (k >= t.m) return;
    std::int32_t node = t.m - 1 + k, size = 1;
    float cost = t.cost[node];
    for (std::int32_t p = t.parent[node]; p >= 0;) {
        const std::int32_t l = t.left[p], r = t.right[p], up = t.parent[p], count = t.count[p];
        const float area = t.area[p], own_cost = t.cost[p];
        const bool from_left = l == node;
        const float sibling_cost = t.cost[from_left ? r : l];
        const auto sibling_size = static_cast<std::int32_t>(atomicExch(mailbox + p, static_cast<std::uint32_t>(size)));
        if (sibling_size == 0) return;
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

/// Leaves of up to this many references are gathered and sorted in registers, with every index known at
/// compile time: a thread's array indexed at run time lives in local memory, which a warp's lanes, each at
/// its own index, reach through scattered sectors.
constexpr int kRegisterSortMax = 8;

/// The triangles of the n <= kRegisterSortMax references under intermediate node v in ids[0, n), in no
/// particular order, INT32_MAX after them. A frontier of subtrees, the root first: each pass replaces every
/// internal one by its left child and appends its right child, its loads issued together (one pass per level
/// of the subtree). The frontier never holds more subtrees than v has leaves.
__device__ void gather_in_registers(const TreeView& t, std::int32_t v, std::int32_t n,
                                    std::int32_t (&ids)[kRegisterSortMax]) {
#pragma unroll
    for (int k = 0; k < kRegisterSortMax; ++k) ids[k] = v;
    for (std::int32_t size = 1; size < n;) {
        std::int32_t left[kRegisterSortMax], right[kRegisterSortMax];
        bool split[kRegisterSortMax];
#pragma unroll
        for (int k = 0; k < kRegisterSortMax; ++k) {
            split[k] = k < size && !t.is_leaf(ids[k]);
            if (split[k]) {
                left[k] = t.left[ids[k]];
                right[k] = t.right[ids[k]];
            }
        }
        const std::int32_t before = size;
#pragma unroll
        for (int k = 0; k < kRegisterSortMax; ++k) {
            if (k >= before || !split[k]) continue;
            ids[k] = left[k];
#pragma unroll
            for (int q = k + 1; q < kRegisterSortMax; ++q)
                if (q == size) ids[q] = right[k];
            ++size;
        }
    }
#pragma unroll
    for (int k = 0; k < kRegisterSortMax; ++k) ids[k] = k < n ? t.leaf_prim[ids[k] - (t.m - 1)] : INT32_MAX;
}

/// Sorts the ids by odd–even transposition, every compare and exchange at fixed places.
__device__ void sort_in_registers(std::int32_t (&ids)[kRegisterSortMax]) {
#pragma unroll
    for (int round = 0; round < kRegisterSortMax; ++round) {
#pragma unroll
        for (int k = round % 2; k + 1 < kRegisterSortMax; k += 2) {
            const std::int32_t lo = min(ids[k], ids[k + 1]), hi = max(ids[k], ids[k + 1]);
            ids[k] = lo;
            ids[k + 1] = hi;
        }
    }
}

struct LargeLeaves {
    std::int32_t* count;
    std::int32_t* node;   ///< final node of each large leaf
    std::int32_t* begin;  ///< its range in the slots
    std::int32_t* end;
};

struct EmitArgs {
    TreeView t;
    const std::int32_t* final_size;
    std::int32_t num_final;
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
    std::int32_t* depth;  ///< the tree's depth, 0 at launch
};

/// Final leaf i of intermediate node v: its references, sorted with repeats merged (large ones are sorted
/// later by CUB).
__device__ void emit_leaf(const EmitArgs& a, std::int32_t i, std::int32_t v, std::int32_t start) {
    a.left[i] = a.right[i] = -1;
    const std::int32_t n = a.t.is_leaf(v) ? 1 : a.t.count[v];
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
    std::int32_t unique;
    if (n <= kRegisterSortMax) {
        std::int32_t ids[kRegisterSortMax];
        if (a.in_place) {
#pragma unroll
            for (int k = 0; k < kRegisterSortMax; ++k) ids[k] = k < n ? out[k] : INT32_MAX;
        } else {
            gather_in_registers(a.t, v, n, ids);
        }
        sort_in_registers(ids);
        unique = 0;
#pragma unroll
        for (int k = 0; k < kRegisterSortMax; ++k)
            if (k < n && (k == 0 || ids[k] != ids[k - 1])) out[unique++] = ids[k];
    } else {
        std::int32_t buf[kThreadSortMax];
        if (a.in_place)
            for (std::int32_t k = 0; k < n; ++k) buf[k] = out[k];
        else
            gather(a.t, v, n, buf);
        insertion_sort(buf, n);
        unique = copy_unique(buf, n, out);
    }
    a.prim_count[i] = unique;
    if (a.freed) a.freed[i] = n - unique;
}

// Pre-order from root paths, for any tree. A final node's index, reference offset and depth are sums over
// the edges of its path to the root: an edge from a left child adds 1 to the index, from a right child 1 plus
// the final size of its left sibling to the index and the sibling's N to the offset, and each edge 1 to the
// depth; a node is final when no edge of its path leaves a node Eq. 2 collapsed. edge_records() writes each
// internal node's edge once, and every internal node then walks its own path (emit_by_paths): no node waits
// for another, and the paths' shared upper edges stay in the caches. An intermediate leaf is emitted by its
// parent, so only internal nodes need records.

/// The edge from internal node u to its parent: the parent, and the index step (-1 where the parent is
/// collapsed, so u and its subtree are no final nodes).
struct EdgeRecords {
    int2* up;                  ///< per internal node, in the tree's cost array (read only by the collapse plan)
    std::int32_t* offset_step; ///< per internal node, in the leaves' part of the count array (a leaf's N is 1)
};

/// The index step and reference offset step of the edge from child c of a node whose left child is l.
__device__ __forceinline__ int2 edge_steps(const TreeView& t, const std::int32_t* final_size, std::int32_t l,
                                           std::int32_t c) {
    if (c == l) return {1, 0};
    return {1 + final_size_of(t, final_size, l), t.is_leaf(l) ? 1 : t.count[l]};
}

/// The edge of every internal node but the root. A leaf's N is read as 1, never from the array that this
/// overwrites.
__global__ void edge_records(TreeView t, const std::int32_t* final_size, EdgeRecords e) {
    const std::int32_t u = blockIdx.x * blockDim.x + threadIdx.x + 1;
    if (u >= t.m - 1) return;
    const std::int32_t p = t.parent[u];
    const int2 step = edge_steps(t, final_size, t.left[p], u);
    e.up[u] = {p, final_size[p] == 1 ? -1 : step.x};
    e.offset_step[u] = step.y;
}

/// Final node i of intermediate node v, whose references begin at `start`: an internal node, or a leaf
/// (emit_leaf) where Eq. 2 collapsed v or v is an intermediate leaf.
__device__ void emit_node(const EmitArgs& a, std::int32_t i, std::int32_t v, std::int32_t start) {
    store_box(a.box + i, load_box(a.t.box + v));
    a.prim_start[i] = start;
    if (final_size_of(a.t, a.final_size, v) == 1) {
        emit_leaf(a, i, v, start);
        return;
    }
    a.left[i] = i + 1;
    a.right[i] = i + 1 + final_size_of(a.t, a.final_size, a.t.left[v]);
    a.prim_count[i] = 0;
    if (a.freed) a.freed[i] = 0;
}

/// Thread u walks from internal node u to the root, summing its path's edges, and, if u is final, emits it
/// and those of its children that are intermediate leaves. (For m = 1 the single thread emits the root leaf.)
__global__ void emit_by_paths(EmitArgs a, EdgeRecords e) {
    const std::int32_t u = blockIdx.x * blockDim.x + threadIdx.x;
    const std::int32_t internal = a.t.m > 1 ? a.t.m - 1 : 1;
    std::int32_t i = 0, start = 0, depth = 0;
    bool final_node = u < internal;
    for (std::int32_t x = u; final_node && x != 0;) {
        const int2 up = e.up[x];
        const std::int32_t offset = e.offset_step[x];
        final_node = up.y > 0;
        i += up.y;
        start += offset;
        ++depth;
        x = up.x;
    }
    std::int32_t deepest = 0;
    if (final_node) {
        emit_node(a, i, u, start);
        deepest = depth;
        if (!a.t.is_leaf(u) && a.final_size[u] != 1) {
            const std::int32_t l = a.t.left[u], r = a.t.right[u];
            if (a.t.is_leaf(l)) emit_node(a, i + 1, l, start);
            if (a.t.is_leaf(r)) {
                const int2 step = edge_steps(a.t, a.final_size, l, r);
                emit_node(a, i + step.x, r, start + step.y);
            }
            if (a.t.is_leaf(l) || a.t.is_leaf(r)) deepest = depth + 1;
        }
    }
    // Every internal node has a deeper leaf, so the deepest node is the depth (0 for a single leaf).
    deepest = __reduce_max_sync(kFullMask, deepest);
    if (threadIdx.x % kWarpWidth == 0) atomicMax(a.depth, deepest);
}

// Pre-order from leaf ranges, for a tree numbered by them (the LBVH's: every node holds the leaves of a range
// of positions, an internal node's id one end of its range). A node precedes another in pre-order when its
// range begins earlier, or begins at the same position and is larger (an ancestor). The final nodes that
// begin at position p form a chain: the largest node that begins there (the root for p = 0, otherwise
// the right child of the node that splits after p - 1) and its left children down to a final leaf. So a
// final node's index is the number of final nodes in the chains of the positions before p, plus its place
// in p's chain; a position strictly inside a final leaf's range begins no final node. Both follow from
// two scans over the positions, and no node waits for its parent. The chains' lengths and their first
// indices live in the tree's parent array, which nothing reads afterwards; their reaches in its costs.

/// The largest node whose range begins at position p: the root for p = 0, internal node p where its range
/// begins at p (its left child is leaf p, or an internal node whose range begins at p), else leaf p.
__device__ std::int32_t chain_top(const TreeView& t, std::int32_t p) {
    if (p == 0 || p >= t.m - 1) return p == 0 ? 0 : t.m - 1 + p;
    const std::int32_t l = t.left[p];
    const bool begins_here = l == t.m - 1 + p || (!t.is_leaf(l) && l - t.count[l] + 1 == p);
    return begins_here ? p : t.m - 1 + p;
}

/// Per position p: the length of its chain down to the first node Eq. 2 makes a leaf (chain[p]) and the last
/// position that node covers (reach[p]).
__global__ void chain_lengths(TreeView t, const std::int32_t* final_size, std::int32_t* chain, std::int32_t* reach) {
    const std::int32_t p = blockIdx.x * blockDim.x + threadIdx.x;
    if (p >= t.m) return;
    std::int32_t x = chain_top(t, p), length = 1;
    while (final_size_of(t, final_size, x) != 1) {
        x = t.left[x];
        ++length;
    }
    chain[p] = length;
    reach[p] = p + t.count[x] - 1;
}

/// A position that a final leaf beginning before it covers (the largest reach before it is at least p)
/// begins no final node.
__global__ void drop_covered_chains(std::int32_t m, const std::int32_t* reach_before, std::int32_t* chain) {
    const std::int32_t p = blockIdx.x * blockDim.x + threadIdx.x;
    if (p < m && reach_before[p] >= p) chain[p] = 0;
}

/// Emits the chain of position p from final index first[p] on: its internal nodes, then its final leaf (a
/// position whose chain was dropped has none: the next one starts at the same index). A node's references
/// begin at p, the first position it covers.
__global__ void emit_chains(EmitArgs a, const std::int32_t* first) {
    const std::int32_t p = blockIdx.x * blockDim.x + threadIdx.x;
    if (p >= a.t.m) return;
    std::int32_t i = first[p];
    if ((p + 1 < a.t.m ? first[p + 1] : a.num_final) == i) return;
    for (std::int32_t x = chain_top(a.t, p);; ++i) {
        store_box(a.box + i, load_box(a.t.box + x));
        a.prim_start[i] = p;
        if (final_size_of(a.t, a.final_size, x) == 1) {
            emit_leaf(a, i, x, p);
            return;
        }
        const std::int32_t l = a.t.left[x];
        a.left[i] = i + 1;
        a.right[i] = i + 1 + final_size_of(a.t, a.final_size, l);
        a.prim_count[i] = 0;
        if (a.freed) a.freed[i] = 0;
        x = l;
    }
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

/// The chains of every position and their first final indices (emit_chains), into the tree's parent array.
std::int32_t* chain_starts(const DeviceTree& tree, const std::int32_t* final_size) {
    const TreeView t = tree.view();
    cudaStream_t s = backend_stream();
    std::int32_t* chain = tree.parent.data();
    auto* reach = reinterpret_cast<std::int32_t*>(tree.cost.data());
    chain_lengths<<<blocks_for(t.m), kBlockSize, 0, s>>>(t, final_size, chain, reach);
    check_launch("chain_lengths");
    exclusive_max_in_place(reach, std::int32_t{-1}, t.m);
    drop_covered_chains<<<blocks_for(t.m), kBlockSize, 0, s>>>(t.m, reach, chain);
    check_launch("drop_covered_chains");
    exclusive_sum(chain, chain, t.m);
    return chain;
}

/// The edge records of every internal node (emit_by_paths), in the tree's costs and its leaves' counts.
EdgeRecords path_edges(const DeviceTree& tree, const std::int32_t* final_size) {
    const TreeView t = tree.view();
    const EdgeRecords e{reinterpret_cast<int2*>(tree.cost.data()), tree.count.data() + (t.m - 1)};
    if (t.m > 2) {
        edge_records<<<blocks_for(t.m - 2), kBlockSize, 0, backend_stream()>>>(t, final_size, e);
        check_launch("edge_records");
    }
    return e;
}

}  // namespace

void leaf_collapse(DeviceTree& tree, const SahParams& sah, bool may_repeat, bool numbered_by_ranges,
                   const std::int32_t* planned, DeviceBvh& out, const std::function<void()>& after_first_sync) {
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
        DeviceBuffer<std::int32_t> counters(planned ? 0 : m, "collapse counters");  // bound, mailboxes
        if (!planned) {
            check(cudaMemsetAsync(counters.data(), 0, counters.bytes(), s), "collapse counters");
            collapse_plan<<<blocks_for(m), kBlockSize, 0, s>>>(
                t, sah, reinterpret_cast<std::uint32_t*>(counters.data() + 1), {final_size, counters.data(), nullptr});
            check_launch("collapse_plan");
        }
        std::uint64_t* words = pinned_words() + kPinnedCollapse;
        check(cudaMemcpyAsync(words, planned ? planned : counters.data(), sizeof(std::int32_t),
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
    // A tree numbered by leaf ranges whose fit planned the collapse is emitted from its positions' chains
    // (into the parents, reaching through the costs); any other from its root paths (edge records in the
    // costs and the leaves' counts).
    const bool by_ranges = numbered_by_ranges && planned;
    const std::int32_t* first = nullptr;
    EdgeRecords edges{};
    if (by_ranges) {
        first = chain_starts(tree, final_size);
        tree.cost.reset();
    } else {
        edges = path_edges(tree, final_size);
        tree.parent.reset();
    }

    out.box = DeviceBuffer<Aabb>(num_final, "BVH boxes");
    out.left = DeviceBuffer<std::int32_t>(num_final, "BVH children");
    out.right = DeviceBuffer<std::int32_t>(num_final, "BVH children");
    out.prim_start = DeviceBuffer<std::int32_t>(num_final, "BVH reference ranges");
    out.prim_count = DeviceBuffer<std::int32_t>(num_final, "BVH reference ranges");
    out.num_nodes = static_cast<std::size_t>(num_final);
    DeviceBuffer<std::int32_t>& depth = out.lazy_trace->trace.depth;  // read by the trace copy's stack
    depth = DeviceBuffer<std::int32_t>(1, "tree depth");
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
    const EmitArgs args{t, final_size, num_final, out.box.data(), out.left.data(), out.right.data(),
                        out.prim_start.data(), out.prim_count.data(), slots.data(), in_place, freed.data(), large,
                        depth.data()};
    if (by_ranges) {
        check(cudaMemcpyAsync(depth.data(), planned + 1, sizeof(std::int32_t), cudaMemcpyDeviceToDevice, s),
              "tree depth");
        emit_chains<<<blocks_for(m), kBlockSize, 0, s>>>(args, first);
        check_launch("emit_chains");
    } else {
        check(cudaMemsetAsync(depth.data(), 0, depth.bytes(), s), "tree depth");
        emit_by_paths<<<blocks_for(m > 1 ? m - 1 : 1), kBlockSize, 0, s>>>(args, edges);
        check_launch("emit_by_paths");
    }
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
