#include <cuda/atomic>

#include <algorithm>
#include <cstdint>

#include "cuda_check.hpp"
#include "cuda_warp.cuh"
#include "launch.cuh"
#include "stream.hpp"
#include "treelet_optimization.cuh"
#include "trbvh/core/treelet.hpp"

namespace trbvh::cuda {

namespace {

// Blocks of two warps, each with its own DP scratch in the block's shared memory; a block's warps take their
// chunks of walk starts independently (treelet_round).
constexpr int kTreeletBlock = 64;
constexpr int kWarpsPerBlock = kTreeletBlock / kWarpWidth;
// 18 blocks of 64 threads per SM (36 warps): the register budget of 56 a thread, which the kernel for up to 7
// leaves meets without spilling; the one for 8 leaves would spill, so it keeps the compiler's choice.
constexpr int treelet_min_blocks(int n) { return n == 8 ? 1 : 18; }
static_assert(sizeof(SubsetSchedule) % 4 == 0 && alignof(SubsetSchedule) <= 4, "copied as 32-bit words");

TreeArrays tree_arrays(const TreeView& t) {
    return {t.left, t.right, t.parent, t.box, t.area, t.count, t.cost, t.m - 1};
}

// Each internal node's mailbox for a round (§4.6): the walk that arrives first at a node leaves its child's
// C(n) there and ends; the second takes it by the same exchange and goes on, so it needs no read of the
// sibling's cost after the arrival. The two marks below are negative NaNs with a payload, which no cost is
// (costs are sums and products of non-negative areas and counts; GPU arithmetic makes NaNs positive).
constexpr std::uint32_t kMailboxEmpty = 0xffffffffu;
/// The mailbox of a node whose walk starts there (both children under γ: no walk arrives).
constexpr std::uint32_t kStartsWalk = 0xfffffffeu;

/// Sets up the mailboxes of a round (§4.6). A node under γ references is no treelet root, and its C(n)
/// is current (set from its children by the fit or by an earlier round, and nothing under it changes before a
/// root above it is processed), so the walks need not pass through it: a root with one child under γ holds
/// that child's cost as if its walk had arrived, and a root with both children under γ starts a walk of its own.
__global__ void mark_walk_starts(TreeArrays t, std::int32_t min_count, std::uint32_t* mailbox,
                                 std::uint32_t* next_chunk) {
    const std::int32_t p = blockIdx.x * blockDim.x + threadIdx.x;
    if (p == 0) *next_chunk = 0;
    if (p >= t.num_internal) return;
    std::uint32_t word = kMailboxEmpty;
    if (t.count[p] >= min_count) {
        const std::int32_t l = t.left[p], r = t.right[p];
        const bool left_below = t.count[l] < min_count, right_below = t.count[r] < min_count;
        if (left_below && right_below)
            word = kStartsWalk;
        else if (left_below || right_below)
            word = __float_as_uint(t.cost[left_below ? l : r]);
    }
    mailbox[p] = word;
}

/// A walk's arrival at `node` from a child of cost `child_cost` (§4.6): the sibling's cost if this walk
/// arrived second, kMailboxEmpty if first. The exchange releases the walk's writes, which the fence
/// after its last treelet ordered before it, and acquires those of the sibling's walk.
__device__ __forceinline__ std::uint32_t arrive(std::uint32_t* mailbox, std::int32_t node, float child_cost) {
    ::cuda::atomic_ref<std::uint32_t, ::cuda::thread_scope_device> word(mailbox[node]);
    return word.exchange(__float_as_uint(child_cost), ::cuda::memory_order_acquire);
}

/// The walks of one chunk (§4.6): `p` is the node where this lane's walk starts, -1 for none. Per thread the
/// walk visits, from `p` up, each node where it arrives second; per warp, each visit's treelet is restructured.
/// `next_node` is the thread's word of shared memory that holds the node its walk visits next while the warp
/// restructures: in a register it would take one more than treelet_min_blocks() allows and be spilled.
template <int N>
__device__ __forceinline__ void walk_chunk(CudaWarp& warp, const TreeArrays& t, const SahParams& sah,
                                           const SubsetSchedule& schedule, TreeletScratchFor<N>& sc,
                                           std::uint32_t* mailbox, std::int32_t* next_node, std::int32_t p) {
    // p is the node this lane's walk visits next (-1 once the walk has ended); the child it comes from and
    // that child's C(n).
    std::int32_t from = -1;
    float from_cost = 0.0f;
    while (__any_sync(kFullMask, p >= 0)) {
        TreeletRoot held{-1, -1, -1, 0.0f};  // held.node stays -1 unless this lane's walk visits a root
        if (p >= 0) {
            // Read with the arrival, not after it: no treelet below p changes p's children, area, N or parent
            // (only one rooted above p, processed after p, can).
            const std::int32_t l = t.left[p], r = t.right[p], count = t.count[p];
            const float area = t.area[p];
            const std::int32_t up = t.parent[p];
            float cost_left, cost_right;
            bool second = true;
            if (from < 0) {
                cost_left = t.cost[l];
                cost_right = t.cost[r];
            } else {
                const std::uint32_t sibling = arrive(mailbox, p, from_cost);
                second = sibling != kMailboxEmpty;
                cost_left = from == l ? from_cost : __uint_as_float(sibling);
                cost_right = from == l ? __uint_as_float(sibling) : from_cost;
            }
            if (second) {
                held = {p, l, r, subtree_cost(sah, area, count, cost_left, cost_right)};
                t.cost[p] = held.cost;
                *next_node = up;
            }
        }
        // Switch from per-thread traversal to per-warp optimization (§4.6). Only the lane that arrived second
        // at a root acquired its subtree; the warp barrier orders that acquisition before the other lanes'
        // reads of the treelet (and the acquisition invalidated the SM's L1, so none reads a stale line).
        std::uint32_t roots = __ballot_sync(kFullMask, held.node >= 0);
        const bool restructures = roots != 0;
        warp.sync();
        while (roots != 0) {
            const int src = lowest_lane(roots);
            roots &= roots - 1u;
            // The root as its lane holds it: the treelet's first reads need not wait for memory.
            const TreeletRoot treelet_root{__shfl_sync(kFullMask, held.node, src),
                                           __shfl_sync(kFullMask, held.left, src),
                                           __shfl_sync(kFullMask, held.right, src),
                                           __shfl_sync(kFullMask, held.cost, src)};
            const float c = restructure_treelet_cost(warp, t, treelet_root, N, schedule, sah, sc);
            if (CudaWarp::lane() == src) held.cost = c;
            warp.sync();
        }
        // Releases the warp's rewrites (every lane's, ordered by the warp barrier before it) to the next
        // arrival of the lane walking on, whose exchange comes after this fence.
        if (restructures) ::cuda::atomic_thread_fence(::cuda::memory_order_acq_rel, ::cuda::thread_scope_device);
        // The walks go on from the roots (a treelet keeps its root's id and parent link).
        from = held.node;
        from_cost = held.cost;
        p = held.node >= 0 ? *next_node : -1;
    }
}

/// One round: lane l of the warp that takes chunk c of 32 internal nodes starts a walk at node 32c + l if
/// mark_walk_starts() chose it, so every node a walk visits is a treelet root (a parent holds at least its
/// children's references). The grid is what fits on the device at once, and a warp whose walks have all
/// ended takes the next chunk from a counter: no warp waits for the other one of its block, and a chunk's
/// walks start as soon as any warp is free. `n` is a template parameter so that the treelet code's loops over
/// leaves unroll and its small arrays stay in registers.
template <int N, int MinBlocks>
__global__ void __launch_bounds__(kTreeletBlock, MinBlocks) treelet_round(TreeArrays t, SahParams sah,
                                                            SubsetSchedule schedule_in,
                                                            std::uint32_t* mailbox, std::uint32_t* next_chunk) {
    // The schedule in shared memory (raw storage: a __shared__ object cannot run its initializers).
    __shared__ std::uint32_t schedule_words[sizeof(SubsetSchedule) / 4];
    __shared__ TreeletScratchFor<N> scratch[kWarpsPerBlock];
    __shared__ std::int32_t next_node[kTreeletBlock];
    for (int i = threadIdx.x; i < static_cast<int>(sizeof(SubsetSchedule) / 4); i += blockDim.x)
        schedule_words[i] = reinterpret_cast<const std::uint32_t*>(&schedule_in)[i];
    __syncthreads();
    const SubsetSchedule& schedule = *reinterpret_cast<const SubsetSchedule*>(schedule_words);

    CudaWarp warp;
    TreeletScratchFor<N>& sc = scratch[threadIdx.x / kWarpWidth];
    // The grid's warps take the first chunks in order, and later ones from the counter (each value kept no longer
    // than it is used, so that none of them is held in a register through the walks).
    std::int32_t chunk = blockIdx.x * kWarpsPerBlock + threadIdx.x / kWarpWidth;
    while (chunk < (t.num_internal + kWarpWidth - 1) / kWarpWidth) {
        // A starting node's mailbox is never exchanged (no walk passes below it), so a plain read.
        const std::int32_t k = chunk * kWarpWidth + CudaWarp::lane();
        walk_chunk<N>(warp, t, sah, schedule, sc, mailbox, next_node + threadIdx.x,
                      k < t.num_internal && mailbox[k] == kStartsWalk ? k : -1);
        if (CudaWarp::lane() == 0)
            chunk = static_cast<std::int32_t>(gridDim.x * kWarpsPerBlock + atomicAdd(next_chunk, 1u));
        chunk = __shfl_sync(kFullMask, chunk, 0);
    }
}

/// Blocks of treelet_round<N> that fit on the device at once.
template <int N>
unsigned resident_round_blocks() {
    static const unsigned blocks = resident_blocks(treelet_round<N, treelet_min_blocks(N)>, kTreeletBlock);
    return blocks;
}

template <int N>
void launch_round(const TreeView& tree, const SahParams& sah, std::int32_t min_count, const SubsetSchedule& schedule,
                  std::uint32_t* mailbox) {
    const auto internal = static_cast<std::size_t>(tree.m - 1);
    std::uint32_t* next_chunk = mailbox + internal;  // the word after the mailboxes
    mark_walk_starts<<<blocks_for(internal), kBlockSize, 0, backend_stream()>>>(tree_arrays(tree), min_count, mailbox,
                                                                                next_chunk);
    check_launch("mark_walk_starts");
    const unsigned blocks = std::min(blocks_for(internal, kTreeletBlock), resident_round_blocks<N>());
    treelet_round<N, treelet_min_blocks(N)><<<blocks, kTreeletBlock, 0, backend_stream()>>>(tree_arrays(tree), sah,
                                                                                           schedule, mailbox,
                                                                                           next_chunk);
    check_launch("treelet_round");
}

}  // namespace

void optimize_treelets(const TreeView& tree, const BuildConfig& config) {
    const int n = config.treelet_size;
    SubsetSchedule schedule;
    make_subset_schedule(n, kWarpWidth, schedule);
    // One mailbox per internal node, then the rounds' chunk counter.
    DeviceBuffer<std::uint32_t> mailbox(tree.m > 1 ? tree.m : 1, "treelet mailboxes");
    // N(root) is the number of references, known here: rounds whose γ exceeds it have no treelet.
    const std::int64_t references = tree.m;
    std::int64_t gamma = config.gamma;
    for (int round = 0; round < config.rounds; ++round) {
        if (references < gamma) break;
        const auto min_count = static_cast<std::int32_t>(gamma);
        switch (n) {
            case 3: launch_round<3>(tree, config.sah, min_count, schedule, mailbox.data()); break;
            case 4: launch_round<4>(tree, config.sah, min_count, schedule, mailbox.data()); break;
            case 5: launch_round<5>(tree, config.sah, min_count, schedule, mailbox.data()); break;
            case 6: launch_round<6>(tree, config.sah, min_count, schedule, mailbox.data()); break;
            case 7: launch_round<7>(tree, config.sah, min_count, schedule, mailbox.data()); break;
            default: launch_round<8>(tree, config.sah, min_count, schedule, mailbox.data()); break;
        }
        gamma = std::min<std::int64_t>(gamma * config.gamma_growth, INT32_MAX);
    }
}

}  // namespace trbvh::cuda
