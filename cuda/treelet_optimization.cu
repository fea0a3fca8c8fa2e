#include <algorithm>
#include <cstdint>

#include "bottom_up_walk.cuh"
#include "cuda_check.hpp"
#include "cuda_warp.cuh"
#include "launch.cuh"
#include "stream.hpp"
#include "treelet_optimization.cuh"
#include "trbvh/core/treelet.hpp"

namespace trbvh::cuda {

namespace {

// Small blocks: a block's registers and shared memory stay taken until its last warp ends, and the walks of
// a block's warps end at very different heights of the tree.
constexpr int kTreeletBlock = 64;
constexpr int kWarpsPerBlock = kTreeletBlock / kWarpWidth;
// 18 blocks of 64 threads per SM (36 warps): the register budget of 56 a thread, which the kernel for up to 7
// leaves meets without spilling; the one for 8 leaves would spill, so it keeps the compiler's choice.
constexpr int treelet_min_blocks(int n) { return n == 8 ? 1 : 18; }
static_assert(sizeof(SubsetSchedule) % 4 == 0 && alignof(SubsetSchedule) <= 4, "copied as 32-bit words");

TreeArrays tree_arrays(const TreeView& t) {
    return {t.left, t.right, t.parent, t.box, t.area, t.count, t.cost, t.m - 1};
}

/// The counter value that marks a walk's starting node; a counter counts at most 2 arrivals.
constexpr std::uint32_t kStartsWalk = 3;

/// Sets up the arrival counters of a round (§4.6). A node under γ references is no treelet root, and its C(n)
/// is current (set from its children by the fit or by an earlier round, and nothing under it changes before a
/// root above it is processed), so the walks need not pass through it: a root counts each child under γ as
/// already arrived, and a root with both children under γ starts a walk of its own.
__global__ void mark_walk_starts(TreeArrays t, std::int32_t min_count, std::uint32_t* arrivals) {
    const std::int32_t p = blockIdx.x * blockDim.x + threadIdx.x;
    if (p >= t.num_internal) return;
    std::uint32_t counter = 0;
    if (t.count[p] >= min_count) {
        const std::uint32_t below = static_cast<std::uint32_t>(t.count[t.left[p]] < min_count) +
                                    static_cast<std::uint32_t>(t.count[t.right[p]] < min_count);
        counter = below == 2 ? kStartsWalk : below;
    }
    arrivals[p] = counter;
}

/// One round: thread k starts a walk at internal node k if mark_walk_starts() chose it, so every node a walk
/// visits is a treelet root (a parent holds at least its children's references). `n` is a template parameter
/// so that the treelet code's loops over leaves unroll and its small arrays stay in registers.
template <int N, int MinBlocks>
__global__ void __launch_bounds__(kTreeletBlock, MinBlocks) treelet_round(TreeArrays t, SahParams sah,
                                                            SubsetSchedule schedule_in,
                                                            std::uint32_t* arrivals) {
    // The schedule in shared memory (raw storage: a __shared__ object cannot run its initializers).
    __shared__ std::uint32_t schedule_words[sizeof(SubsetSchedule) / 4];
    __shared__ TreeletScratchFor<N> scratch[kWarpsPerBlock];
    for (int i = threadIdx.x; i < static_cast<int>(sizeof(SubsetSchedule) / 4); i += blockDim.x)
        schedule_words[i] = reinterpret_cast<const std::uint32_t*>(&schedule_in)[i];
    __syncthreads();
    const SubsetSchedule& schedule = *reinterpret_cast<const SubsetSchedule*>(schedule_words);

    CudaWarp warp;
    TreeletScratchFor<N>& sc = scratch[threadIdx.x / kWarpWidth];
    const std::int32_t k = blockIdx.x * blockDim.x + threadIdx.x;
    // The node this lane's walk visits next; -1 once the walk has ended. Other walks may be counting at k
    // already (hence an atomic read), but never at a starting node: no walk passes below it.
    std::int32_t p = -1;
    if (k < t.num_internal) {
        const ::cuda::atomic_ref<std::uint32_t, ::cuda::thread_scope_device> counter(arrivals[k]);
        if (counter.load(::cuda::memory_order_relaxed) == kStartsWalk) p = k;
    }
    bool starting = true;
    while (__any_sync(kFullMask, p >= 0)) {
        bool root = false;
        std::int32_t up = -1;
        TreeletRoot held{};
        if (p >= 0) {
            // Read before the arrival: no treelet below p changes p's children, area, N or parent (only
            // one rooted above p, processed after p, can), so these reads need not wait for the counter.
            const std::int32_t l = t.left[p], r = t.right[p], count = t.count[p];
            const float area = t.area[p];
            up = t.parent[p];
            if (starting || second_arrival(arrivals, p)) {
                held = {p, l, r, subtree_cost(sah, area, count, t.cost[l], t.cost[r])};
                t.cost[p] = held.cost;
                root = true;
            } else {
                p = -1;
            }
        }
        starting = false;
        // Switch from per-thread traversal to per-warp optimization (§4.6).
        std::uint32_t roots = __ballot_sync(kFullMask, root);
        // Every lane reads and rewrites the treelets, but only the lane that arrived second at a root acquired
        // its subtree, and only the lane walking on releases the rewrite at the next parent: acquire-release
        // fences at device scope in all lanes make both orderings hold for the whole warp.
        const bool restructures = roots != 0;
        if (restructures) ::cuda::atomic_thread_fence(::cuda::memory_order_acq_rel, ::cuda::thread_scope_device);
        warp.sync();
        while (roots != 0) {
            const int src = lowest_lane(roots);
            roots &= roots - 1u;
            // The root as its lane holds it: the treelet's first reads need not wait for memory.
            const TreeletRoot treelet_root{__shfl_sync(kFullMask, held.node, src),
                                           __shfl_sync(kFullMask, held.left, src),
                                           __shfl_sync(kFullMask, held.right, src),
                                           __shfl_sync(kFullMask, held.cost, src)};
            restructure_treelet(warp, t, treelet_root, N, schedule, sah, sc);
            warp.sync();
        }
        if (restructures) ::cuda::atomic_thread_fence(::cuda::memory_order_acq_rel, ::cuda::thread_scope_device);
        if (p >= 0) p = up;  // a treelet keeps its root's parent link
    }
}

template <int N>
void launch_round(const TreeView& tree, const SahParams& sah, std::int32_t min_count, const SubsetSchedule& schedule,
                  std::uint32_t* arrivals) {
    const auto internal = static_cast<std::size_t>(tree.m - 1);
    mark_walk_starts<<<blocks_for(internal), kBlockSize, 0, backend_stream()>>>(tree_arrays(tree), min_count, arrivals);
    check_launch("mark_walk_starts");
    const unsigned blocks = blocks_for(internal, kTreeletBlock);
    treelet_round<N, treelet_min_blocks(N)><<<blocks, kTreeletBlock, 0, backend_stream()>>>(tree_arrays(tree), sah,
                                                                                           schedule, arrivals);
    check_launch("treelet_round");
}

}  // namespace

void optimize_treelets(const TreeView& tree, const BuildConfig& config) {
    const int n = config.treelet_size;
    SubsetSchedule schedule;
    make_subset_schedule(n, kWarpWidth, schedule);
    DeviceBuffer<std::uint32_t> arrivals(tree.m > 1 ? tree.m - 1 : 1, "treelet counters");
    // N(root) is the number of references, known here: rounds whose γ exceeds it have no treelet.
    const std::int64_t references = tree.m;
    std::int64_t gamma = config.gamma;
    for (int round = 0; round < config.rounds; ++round) {
        if (references < gamma) break;
        const auto min_count = static_cast<std::int32_t>(gamma);
        switch (n) {
            case 3: launch_round<3>(tree, config.sah, min_count, schedule, arrivals.data()); break;
            case 4: launch_round<4>(tree, config.sah, min_count, schedule, arrivals.data()); break;
            case 5: launch_round<5>(tree, config.sah, min_count, schedule, arrivals.data()); break;
            case 6: launch_round<6>(tree, config.sah, min_count, schedule, arrivals.data()); break;
            case 7: launch_round<7>(tree, config.sah, min_count, schedule, arrivals.data()); break;
            default: launch_round<8>(tree, config.sah, min_count, schedule, arrivals.data()); break;
        }
        gamma = std::min<std::int64_t>(gamma * config.gamma_growth, INT32_MAX);
    }
}

}  // namespace trbvh::cuda
