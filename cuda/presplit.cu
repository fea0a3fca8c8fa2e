#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <cub/block/block_reduce.cuh>
#include <cuda/atomic>
#include <cuda/functional>

#include "cuda_check.hpp"
#include "device_scan.cuh"
#include "launch.cuh"
#include "morton_codes.cuh"
#include "presplit.cuh"
#include "stream.hpp"
#include "trbvh/core/split.hpp"
#include "trbvh/core/split_scale.hpp"
#include "trbvh/core/warp.hpp"
#include "unchecked_mesh.cuh"

namespace trbvh::cuda {

namespace {

/// As on the CPU: no more references than the intermediate tree's int32 node ids can number.
constexpr std::int64_t kMaxReferences = std::int64_t{1} << 30;

/// p_t of every triangle (Eq. 6), and the largest of them: priorities are >= +0, whose bit patterns order as ints.
/// A block reduces first (CUB), so that one word takes an atomic per block rather than per warp. Blocks of kBlockSize.
__global__ void priorities(UncheckedMesh mesh, const std::int32_t* prim, std::int64_t m, const Aabb* grid_bounds,
                           float* priority, int* max_bits) {
    using BlockMax = cub::BlockReduce<int, kBlockSize>;
    __shared__ typename BlockMax::TempStorage reduce;
    const std::int64_t t = blockIdx.x * static_cast<std::int64_t>(blockDim.x) + threadIdx.x;
    int bits = 0;
    if (t < m) {
        Vec3 a, b, c;
        mesh.triangle(prim[t], a, b, c);
        const float p = split_priority(morton_grid(*grid_bounds), a, b, c);
        priority[t] = p;
        bits = __float_as_int(p);
    }
    bits = BlockMax(reduce).Reduce(bits, ::cuda::maximum<>{});
    if (threadIdx.x == 0 && bits != 0) atomicMax(max_bits, bits);
}

/// §5.1's parallel reductions over the priorities. Each is an integer sum, exact in any order.
/// Σp_t in split.hpp's fixed point, relative to the exponent of the largest p_t (max_bits, from priorities); one
/// atomic per block, after a block sum (CUB). Blocks of kBlockSize.
__global__ void fixed_point_sum(const float* priority, std::int64_t m, const int* max_bits, unsigned long long* out) {
    using BlockSum = cub::BlockReduce<unsigned long long, kBlockSize>;
    __shared__ typename BlockSum::TempStorage reduce;
    int e_max;
    frexpf(__int_as_float(*max_bits), &e_max);
    unsigned long long sum = 0;
    for (std::int64_t t = blockIdx.x * static_cast<std::int64_t>(blockDim.x) + threadIdx.x; t < m;
         t += static_cast<std::int64_t>(gridDim.x) * blockDim.x)
        sum += priority_fixed_point(priority[t], e_max);
    sum = BlockSum(reduce).Sum(sum);
    if (threadIdx.x == 0 && sum != 0) atomicAdd(out, sum);
}

/// Values of D whose Σ min(⌊D·p_t⌋, cap) one pass takes together: a whole block of bisection rounds.
constexpr int kMaxCandidates = 64;
struct Candidates {
    double d[kMaxCandidates];
    double d_max;  ///< the largest of them
    int n;
};

constexpr int kTotalsBlock = 256;   ///< threads of a block, shared out evenly among the candidates
constexpr int kTotalsChunk = 1024;  ///< the most priorities a block stages in shared memory at a time
/// Blocks a pass of split_totals aims at: with 63 candidates a block's threads take each kept priority in
/// groups of 4, so a small mesh goes over more blocks with smaller chunks rather than a few long loops.
constexpr std::int64_t kTotalsBlocksWanted = 512;

/// The priorities a block of split_totals stages at a time for m of them: a multiple of kTotalsBlock, at most
/// kTotalsChunk, small enough to give kTotalsBlocksWanted blocks where m allows.
int totals_chunk(std::int64_t m) {
    const std::int64_t per_block = (m + kTotalsBlocksWanted - 1) / kTotalsBlocksWanted;
    const std::int64_t rounded = (per_block + kTotalsBlock - 1) / kTotalsBlock * kTotalsBlock;
    return static_cast<int>(rounded < kTotalsBlock ? kTotalsBlock : (rounded > kTotalsChunk ? kTotalsChunk : rounded));
}

/// Σ min(⌊D·p_t⌋, cap) for every candidate D at once. A block stages a chunk of priorities, keeping only those
/// that the largest D splits at all (D·p_t >= 1; products round monotonically, so no smaller D splits the
/// others), and the threads of one candidate (a block's threads over the candidate count rounded up to a
/// power of two) go through them together. Integer sums: the order in which the kept priorities land is free.
/// The candidates are `given`, or those in device memory at `found` if it is not null. `chunk_size`: see
/// totals_chunk().
__global__ void __launch_bounds__(kTotalsBlock)
    split_totals(const float* priority, std::int64_t m, int chunk_size, Candidates given, const Candidates* found,
                 std::int64_t cap, unsigned long long* out) {
    __shared__ float chunk[kTotalsChunk];
    __shared__ int kept;
    __shared__ unsigned long long block_sum[kMaxCandidates];
    const int n = found ? found->n : given.n;
    const double d_max = found ? found->d_max : given.d_max;
    const int lanes = n > 1 ? 1 << (32 - __clz(n - 1)) : 1;  // threads per group, one per candidate
    const int groups = kTotalsBlock / lanes;
    const int j = static_cast<int>(threadIdx.x) % lanes, group = static_cast<int>(threadIdx.x) / lanes;
    if (threadIdx.x < kMaxCandidates) block_sum[threadIdx.x] = 0;
    const double d = j < n ? (found ? found->d[j] : given.d[j]) : 0.0;
    unsigned long long sum = 0;
    for (std::int64_t base = blockIdx.x * static_cast<std::int64_t>(chunk_size); base < m;
         base += static_cast<std::int64_t>(gridDim.x) * chunk_size) {
        __syncthreads();
        if (threadIdx.x == 0) kept = 0;
        __syncthreads();
        for (int k = static_cast<int>(threadIdx.x); k < chunk_size; k += kTotalsBlock) {
            const float p = base + k < m ? priority[base + k] : 0.0f;
            const bool splits = !(d_max * static_cast<double>(p) < 1.0);  // a NaN is kept, as split_count counts it
            const std::uint32_t votes = __ballot_sync(0xffffffffu, splits);
            const int lane = static_cast<int>(threadIdx.x) & 31;
            int first = 0;
            if (lane == 0 && votes != 0) first = atomicAdd(&kept, __popc(votes));
            first = __shfl_sync(0xffffffffu, first, 0);
            if (splits) chunk[first + __popc(votes & ((1u << lane) - 1u))] = p;
        }
        __syncthreads();
        if (j < n)
            for (int k = group; k < kept; k += groups)
                sum += static_cast<unsigned long long>(split_count(d, chunk[k], cap));
    }
    // Threads of one candidate within a warp first sum in registers (lanes apart by multiples of `lanes`), so
    // that a candidate's shared sum takes an atomic per warp, not per thread.
    for (int offset = 16; offset >= lanes; offset /= 2) sum += __shfl_xor_sync(0xffffffffu, sum, offset);
    __syncthreads();
    if (j < n && sum != 0 && (static_cast<int>(threadIdx.x) & 31) < lanes) atomicAdd(&block_sum[j], sum);
    __syncthreads();
    if (static_cast<int>(threadIdx.x) < n && block_sum[threadIdx.x] != 0)
        atomicAdd(&out[threadIdx.x], block_sum[threadIdx.x]);
}

/// Where the first search sync finds its values among the u64 words of the sums' buffer.
enum ReportWord {
    kFixedSum = 0,      ///< Σp_t in fixed point
    kDMinSplits = 1,    ///< Σ min(⌊D_min·p_t⌋, s_max + 1)
    kMaxBits = 2,       ///< the largest priority's bits
    kDMin = 3,          ///< D_min's bits, 0 for none
    kBlockCount = 4,    ///< how many candidates the first block of bisection rounds has
    kBlockSplits = 5,   ///< their sums, kMaxCandidates words
    kBlockValues = kBlockSplits + kMaxCandidates,  ///< their values' bits
    kReportWords = kBlockValues + kMaxCandidates
};
static_assert(kPinnedPresplit + kReportWords <= kPinnedWords, "the report fits the pre-split's pinned words");
static_assert((1 << kSplitBisectionRounds) - 1 <= kMaxCandidates, "a block of bisection rounds fits Candidates");

/// Eq. 3's D_min from the maximum and the fixed-point Σp_t, as split_scale finds it, so that its sum can be
/// taken before the host has seen Σp_t; no candidate when no priority is positive. Reports the maximum and D_min.
__global__ void eq3_candidate(const int* max_bits, std::int64_t s_max, Candidates* c, unsigned long long* report) {
    const float p_max = __int_as_float(*max_bits);
    report[kMaxBits] = static_cast<unsigned int>(*max_bits);
    report[kDMin] = 0;
    c->n = 0;
    if (!(p_max > 0.0f)) return;
    int e_max;
    frexpf(p_max, &e_max);
    c->d[0] = c->d_max = eq3_d_min(s_max, priority_sum_of_fixed_point(report[kFixedSum], e_max));
    c->n = 1;
    report[kDMin] = static_cast<unsigned long long>(__double_as_longlong(c->d[0]));
}

/// The candidates split_scale hands to prefetch first, once D_min's sum is known: Eq. 4's D_max and the
/// entries of `rounds` rounds of bisection of [D_min, D_max], one thread each, as split_scale computes them (the
/// same functions, IEEE double arithmetic without contractions). Entries the bisection never tries are taken
/// too: each is a value of D like any other, and its sum is its own. None when split_scale would not bisect
/// from D_min (it gives too many splits, or exactly s_max). Reports them, so that the host pairs each sum with
/// its value. One block of at least 2^rounds − 1 threads.
__global__ void first_bisection_block(const Candidates* d_min, std::int64_t s_max, int rounds, Candidates* c,
                                      unsigned long long* report) {
    const std::int64_t count = static_cast<std::int64_t>(report[kDMinSplits]);
    const bool bisects = d_min->n == 1 && count < s_max;
    const int n = bisects ? (1 << rounds) - 1 : 0;
    const double lo = d_min->d[0];
    const double hi = bisects ? eq4_d_max(lo, count, s_max, __int_as_float(static_cast<int>(report[kMaxBits]))) : 0.0;
    const int k = static_cast<int>(threadIdx.x);
    if (k < n) {
        double value;
        bisection_candidate(lo, hi, static_cast<std::uint32_t>(k), value);
        c->d[k] = value;
        report[kBlockValues + k] = static_cast<unsigned long long>(__double_as_longlong(value));
    }
    if (k == 0) {
        c->n = n;
        c->d_max = hi;  // every entry lies in [D_min, D_max]
        report[kBlockCount] = static_cast<unsigned long long>(n);
    }
}

unsigned reduction_blocks(std::int64_t m, std::int64_t per_block) {
    const std::int64_t b = (m + per_block - 1) / per_block;
    return b < 1 ? 1u : (b < 1024 ? static_cast<unsigned>(b) : 1024u);
}

/// Meshes up to this many triangles take the sums of all six rounds of bisection in one pass (63 candidates),
/// larger ones kSplitPrefetchRounds at a time.
constexpr std::int64_t kOnePassSearchMax = std::int64_t{1} << 21;

/// The sums split_scale (core/split_scale.hpp) asks for, on the GPU. The maximum comes with the priorities;
/// Σp_t, the sum for Eq. 3's D_min and the sums of the first block of bisection rounds (its candidates found
/// on the GPU from D_min's sum) follow it without a trip to the host, so the host waits once for all of them.
/// The sums of later blocks, which split_scale hands over in advance, are taken in one pass and kept for it to ask.
class DevicePrioritySums {
public:
    DevicePrioritySums(const float* priority, std::int64_t m, std::int64_t s_max, const int* max_bits)
        : priority_(priority), m_(m), s_max_(s_max), max_bits_(max_bits), result_(kReportWords, "split sums"),
          candidates_(2, "split candidates") {}

    float max_priority() {
        cudaStream_t s = backend_stream();
        unsigned long long* report = result_.data();
        check(cudaMemsetAsync(report, 0, result_.bytes(), s), "split sums");
        fixed_point_sum<<<reduction_blocks(m_, kBlockSize), kBlockSize, 0, s>>>(priority_, m_, max_bits_,
                                                                                 report + kFixedSum);
        check_launch("fixed_point_sum");
        eq3_candidate<<<1, 1, 0, s>>>(max_bits_, s_max_, candidates_.data(), report);
        check_launch("eq3_candidate");
        split_totals<<<reduction_blocks(m_, chunk_), kTotalsBlock, 0, s>>>(
            priority_, m_, chunk_, Candidates{}, candidates_.data(), s_max_ + 1, report + kDMinSplits);
        check_launch("split_totals");
        first_bisection_block<<<1, kMaxCandidates, 0, s>>>(candidates_.data(), s_max_, prefetch_rounds(),
                                                           candidates_.data() + 1, report);
        check_launch("first_bisection_block");
        split_totals<<<reduction_blocks(m_, chunk_), kTotalsBlock, 0, s>>>(
            priority_, m_, chunk_, Candidates{}, candidates_.data() + 1, s_max_ + 1, report + kBlockSplits);
        check_launch("split_totals");
        std::uint64_t* words = pinned_words() + kPinnedPresplit;
        check(cudaMemcpyAsync(words, report, result_.bytes(), cudaMemcpyDeviceToHost, s), "reading a split sum");
        synchronize("reading a split sum");
        float p_max;
        const auto p_max_bits = static_cast<std::uint32_t>(words[kMaxBits]);
        std::memcpy(&p_max, &p_max_bits, sizeof(p_max));
        fixed_sum_ = words[kFixedSum];
        known_.clear();
        if (p_max > 0.0f) known_.emplace_back(as_double(words[kDMin]), static_cast<std::int64_t>(words[kDMinSplits]));
        for (std::uint64_t k = 0; k < words[kBlockCount]; ++k)
            known_.emplace_back(as_double(words[kBlockValues + k]), static_cast<std::int64_t>(words[kBlockSplits + k]));
        return p_max;
    }

    /// The fixed-point sum taken by max_priority, whose e_max split_scale passes back.
    double priority_sum(int e_max) const { return priority_sum_of_fixed_point(fixed_sum_, e_max); }

    int prefetch_rounds() const { return m_ <= kOnePassSearchMax ? kSplitBisectionRounds : kSplitPrefetchRounds; }

    std::int64_t total_splits(double d) {
        for (const auto& [value, count] : known_)
            if (value == d) return count;
        return take({d}).front();
    }

    /// Takes the sums of `ds` in one pass, unless they are known already (the first block is).
    void prefetch(const std::vector<double>& ds) {
        bool all_known = true;
        for (double d : ds) {
            bool found = false;
            for (const auto& entry : known_) found = found || entry.first == d;
            all_known = all_known && found;
        }
        if (all_known) return;
        const std::vector<std::int64_t> counts = take(ds);
        known_.clear();
        for (std::size_t k = 0; k < counts.size(); ++k) known_.emplace_back(ds[k], counts[k]);
    }

private:
    static double as_double(std::uint64_t bits) {
        double d;
        std::memcpy(&d, &bits, sizeof d);
        return d;
    }

    std::vector<std::int64_t> take(const std::vector<double>& ds) {
        if (ds.empty()) return {};
        Candidates c{};
        c.n = static_cast<int>(ds.size() < kMaxCandidates ? ds.size() : kMaxCandidates);
        c.d_max = 0.0;
        for (int k = 0; k < c.n; ++k) {
            c.d[k] = ds[static_cast<std::size_t>(k)];
            c.d_max = c.d[k] > c.d_max ? c.d[k] : c.d_max;
        }
        cudaStream_t s = backend_stream();
        check(cudaMemsetAsync(result_.data(), 0, result_.bytes(), s), "split sums");
        split_totals<<<reduction_blocks(m_, chunk_), kTotalsBlock, 0, s>>>(priority_, m_, chunk_, c, nullptr,
                                                                            s_max_ + 1, result_.data());
        check_launch("split_totals");
        std::uint64_t* words = pinned_words() + kPinnedPresplit + 2;
        check(cudaMemcpyAsync(words, result_.data(), c.n * sizeof(unsigned long long), cudaMemcpyDeviceToHost, s),
              "reading a split sum");
        synchronize("reading a split sum");
        return std::vector<std::int64_t>(words, words + c.n);
    }

    const float* priority_;
    std::int64_t m_, s_max_;
    int chunk_ = totals_chunk(m_);
    const int* max_bits_;
    DeviceBuffer<unsigned long long> result_;
    DeviceBuffer<Candidates> candidates_;  ///< D_min, then the first block of bisection rounds
    unsigned long long fixed_sum_ = 0;
    std::vector<std::pair<double, std::int64_t>> known_;
};

/// s_t + 1, the slots of triangle t; slot_count[m] = 0 so that an exclusive scan also gives the total.
__global__ void slot_counts(const float* priority, std::int64_t m, double d, std::int64_t cap, std::int64_t* slots) {
    const std::int64_t t = blockIdx.x * static_cast<std::int64_t>(blockDim.x) + threadIdx.x;
    if (t < m) slots[t] = 1 + split_count(d, priority[t], cap);
    if (t == m) slots[t] = 0;
}

/// A split task and the first of the s + 1 output slots it owns.
struct PoolTask {
    SplitTask task;
    std::int32_t pos;
};

constexpr int kPoolWarps = 4;        ///< warps per block of the split kernel
constexpr int kPoolCapacity = 128;   ///< tasks per warp's pool

/// Where a warp's pool takes new tasks from: the triangles (tasks == nullptr), or tasks left over by an
/// earlier launch whose pools were full.
struct TaskSource {
    const Aabb* box;
    const std::int32_t* prim;
    const std::int64_t* offset;
    const PoolTask* tasks;
    std::int64_t count;
};

struct SplitOutput {
    Aabb* box;
    std::int32_t* prim;
    std::int32_t* filled;
    /// Pieces for the next launch, written from the back of the array, whose front is the task exchange.
    PoolTask* overflow;
    std::int64_t overflow_capacity;
    std::int32_t* overflow_count;
    unsigned long long* unused;  ///< slots left empty by pieces too thin to cut

    __device__ void emit(std::int32_t pos, const Aabb& b, std::int32_t p) const {
        box[pos] = b;
        prim[pos] = p;
        filled[pos] = 1;
    }
};

/// Tasks that warps hand to one another, so that a warp whose pool holds many tasks (a run of large triangles,
/// which neighbour one another in many meshes) does not split them alone while other warps have nothing left:
/// a warp holding two rounds of tasks or more while some warp waits hands 32 of them over. The chunks of 32
/// lie at the front of the overflow array. Each task of a launch makes one split, so the exchange's tasks and
/// the overflow's together number at most s_max, the array's size, and a chunk is never reused.
struct TaskExchange {
    PoolTask* slot;
    unsigned long long* reserved;  ///< tasks in chunks a giver has taken (a multiple of 32)
    unsigned long long* claimed;   ///< tasks in chunks a taker has taken
    std::int32_t* ready;           ///< per chunk: 1 once its tasks are written
    std::int32_t* busy;            ///< started warps that hold tasks or may still fetch some
    std::int32_t* waiting;         ///< warps without work waiting for some
};

using DeviceCounter = ::cuda::atomic_ref<unsigned long long, ::cuda::thread_scope_device>;
using DeviceFlag = ::cuda::atomic_ref<std::int32_t, ::cuda::thread_scope_device>;

/// Backoff of a warp waiting for tasks, in ns (__nanosleep sleeps up to twice as long).
constexpr unsigned kFirstSleep = 32, kLongestSleep = 256;
/// Warps that wait for tasks at most; others end at once (the few that wait take what is handed over).
constexpr int kMaxWaiting = 64;

/// Fills the empty pool of a warp that is no longer busy with 32 tasks from the exchange; false when there is
/// nothing to wait for: no busy warp (only one holding tasks can hand some over; a warp that starts later finds
/// the source used up) and no chunk left in the exchange. A warp that gives tasks away stays busy while it holds
/// any, and takes back its own chunks if no other warp does.
__device__ bool take_tasks(const TaskExchange& x, PoolTask* pool, unsigned lane) {
    bool waited = false;
    for (unsigned sleep_ns = kFirstSleep;; sleep_ns = min(2 * sleep_ns, kLongestSleep)) {
        long long chunk = -1;
        int over = 0;
        if (lane == 0) {
            DeviceCounter claimed(*x.claimed), reserved(*x.reserved);
            for (unsigned long long c = claimed.load(::cuda::memory_order_relaxed);
                 c < reserved.load(::cuda::memory_order_relaxed);) {
                if (claimed.compare_exchange_weak(c, c + kWarpWidth, ::cuda::memory_order_relaxed)) {
                    chunk = static_cast<long long>(c);
                    break;
                }
            }
            if (chunk >= 0) {
                atomicAdd(x.busy, 1);
            } else {
                over = DeviceFlag(*x.busy).load(::cuda::memory_order_relaxed) == 0 ||
                       (!waited && DeviceFlag(*x.waiting).load(::cuda::memory_order_relaxed) >= kMaxWaiting);
            }
            if ((chunk >= 0 || over) && waited) atomicSub(x.waiting, 1);
            if (chunk < 0 && !over && !waited) atomicAdd(x.waiting, 1);
        }
        chunk = __shfl_sync(0xffffffffu, chunk, 0);
        if (chunk >= 0) {
            // The giver reserved the chunk before writing it: wait for its release.
            DeviceFlag ready(x.ready[chunk / kWarpWidth]);
            while (ready.load(::cuda::memory_order_acquire) == 0) __nanosleep(kFirstSleep);
            pool[lane] = x.slot[chunk + lane];
            __syncwarp();
            return true;
        }
        if (__shfl_sync(0xffffffffu, over, 0)) return false;
        waited = true;
        __nanosleep(sleep_ns);
    }
}

/// Hands the 32 oldest tasks of a pool of `size` >= 64 (those with the most splits left) to the exchange.
__device__ void give_tasks(const TaskExchange& x, PoolTask* pool, int size, unsigned lane) {
    unsigned long long chunk = 0;
    if (lane == 0) chunk = atomicAdd(x.reserved, static_cast<unsigned long long>(kWarpWidth));
    chunk = __shfl_sync(0xffffffffu, chunk, 0);
    x.slot[chunk + lane] = pool[lane];
    for (int j = 0; j + kWarpWidth < size; j += kWarpWidth) {  // the rest moves down by 32
        PoolTask t;
        const bool moves = j + kWarpWidth + static_cast<int>(lane) < size;
        if (moves) t = pool[j + kWarpWidth + lane];
        __syncwarp();
        if (moves) pool[j + lane] = t;
        __syncwarp();
    }
    // After the warp's barrier every lane's slot is written: one release publishes them all.
    if (lane == 0) DeviceFlag(x.ready[chunk / kWarpWidth]).store(1, ::cuda::memory_order_release);
}

/// One split task of a lane (§5.1): its pieces with splits left go to `piece` and `push`, the others out as
/// references; a box too thin to cut stays one reference, its splits unused. `kWhole`: the task's box holds
/// the whole triangle, which then needs no clip (split_whole_triangle_task).
template <bool kWhole>
__device__ void run_task(const MortonGrid& grid, const SplitOutput& out, const PoolTask& mine, Vec3 a, Vec3 b, Vec3 c,
                         PoolTask (&piece)[2], bool (&push)[2]) {
    const bool cut = kWhole ? split_whole_triangle_task(grid, a, b, c, mine.task, piece[0].task, piece[1].task)
                            : split_task(grid, a, b, c, mine.task, piece[0].task, piece[1].task);
    if (!cut) {
        out.emit(mine.pos, mine.task.box, mine.task.prim);  // too thin to cut: its splits go unused
        atomicAdd(out.unused, static_cast<unsigned long long>(mine.task.splits));
        return;
    }
    piece[0].pos = mine.pos;
    piece[1].pos = mine.pos + piece[0].task.splits + 1;
    for (int j = 0; j < 2; ++j) {
        if (piece[j].task.splits == 0)
            out.emit(piece[j].pos, piece[j].task.box, piece[j].task.prim);
        else
            push[j] = true;
    }
}

/// The warp's new pieces onto its pool of `size` tasks, or to the next launch when they would overfill it;
/// returns the pool's new size.
__device__ int push_pieces(PoolTask* pool, int size, const PoolTask (&piece)[2], const bool (&push)[2], unsigned lane,
                           const SplitOutput& out) {
    const unsigned lower = (1u << lane) - 1u;
    const unsigned first = __ballot_sync(0xffffffffu, push[0]);
    const unsigned second = __ballot_sync(0xffffffffu, push[1]);
    const int pieces = __popc(first) + __popc(second);
    PoolTask* dst = pool + size;
    if (size + pieces > kPoolCapacity) {
        int base = 0;
        if (lane == 0 && pieces > 0) base = atomicAdd(out.overflow_count, pieces);
        dst = out.overflow + (out.overflow_capacity - __shfl_sync(0xffffffffu, base, 0) - pieces);
    } else {
        size += pieces;
    }
    if (push[0]) dst[__popc(first & lower)] = piece[0];
    if (push[1]) dst[__popc(first) + __popc(second & lower)] = piece[1];
    __syncwarp();
    return size;
}

/// §5.1's per-warp pool of split tasks in shared memory. A triangle's first task, whose box is the
/// triangle's own, is split as it is fetched, without the clip; the pool's tasks are clipped to their boxes.
__global__ void __launch_bounds__(kPoolWarps * kWarpWidth)
    split_pool(UncheckedMesh mesh, const Aabb* grid_bounds, TaskSource src, unsigned long long* next, SplitOutput out,
               TaskExchange exchange) {
    __shared__ PoolTask pools[kPoolWarps][kPoolCapacity];
    PoolTask* pool = pools[threadIdx.x / kWarpWidth];
    const unsigned lane = threadIdx.x % kWarpWidth;
    const MortonGrid grid = morton_grid(*grid_bounds);
    int size = 0;  // the same in every lane
    bool source_left = true;
    if (lane == 0) atomicAdd(exchange.busy, 1);
    __syncwarp();
    while (true) {
        if (size < kWarpWidth && source_left) {
            // Fetch the next 32 inputs; triangles without splits are references already.
            unsigned long long base = 0;
            if (lane == 0) base = atomicAdd(next, static_cast<unsigned long long>(kWarpWidth));
            base = __shfl_sync(0xffffffffu, base, 0);
            if (static_cast<std::int64_t>(base) >= src.count) {
                source_left = false;
                continue;
            }
            const std::int64_t i = static_cast<std::int64_t>(base) + lane;
            PoolTask piece[2];
            bool push[2] = {false, false};
            if (i < src.count) {
                if (src.tasks) {
                    piece[0] = src.tasks[i];
                    push[0] = true;
                } else {
                    const auto pos = static_cast<std::int32_t>(src.offset[i]);
                    const auto splits = static_cast<std::int32_t>(src.offset[i + 1] - src.offset[i] - 1);
                    const PoolTask t{{src.box[i], src.prim[i], splits}, pos};
                    if (splits == 0) {
                        out.emit(pos, t.task.box, t.task.prim);
                    } else {
                        Vec3 a, b, c;
                        mesh.triangle(t.task.prim, a, b, c);
                        if (box_holds_triangle(a, b, c, t.task.box)) {
                            run_task<true>(grid, out, t, a, b, c, piece, push);
                        } else {
                            piece[0] = t;
                            push[0] = true;
                        }
                    }
                }
            }
            size = push_pieces(pool, size, piece, push, lane, out);
            continue;
        }
        if (size == 0) {
            if (lane == 0) atomicSub(exchange.busy, 1);
            if (!take_tasks(exchange, pool, lane)) return;
            size = kWarpWidth;
            continue;
        }

        // Up to 32 tasks off the top of the pool, one per lane.
        const int k = size < kWarpWidth ? size : kWarpWidth;
        const bool have = static_cast<int>(lane) < k;
        PoolTask mine;
        if (have) mine = pool[size - k + static_cast<int>(lane)];
        size -= k;
        __syncwarp();
        PoolTask piece[2];
        bool push[2] = {false, false};
        if (have) {
            Vec3 a, b, c;
            mesh.triangle(mine.task.prim, a, b, c);
            run_task<false>(grid, out, mine, a, b, c, piece, push);
        }
        size = push_pieces(pool, size, piece, push, lane, out);
        if (size >= 2 * kWarpWidth) {
            int waiting = 0;
            if (lane == 0) waiting = DeviceFlag(*exchange.waiting).load(::cuda::memory_order_relaxed);
            if (__shfl_sync(0xffffffffu, waiting, 0) > 0) {
                give_tasks(exchange, pool, size, lane);
                size -= kWarpWidth;
            }
        }
    }
}

__global__ void gather_filled(std::int64_t slots, const std::int32_t* filled, const std::int32_t* index, const Aabb* box,
                              const std::int32_t* prim, Aabb* dense_box, std::int32_t* dense_prim) {
    const std::int64_t i = blockIdx.x * static_cast<std::int64_t>(blockDim.x) + threadIdx.x;
    if (i >= slots || !filled[i]) return;
    dense_box[index[i]] = box[i];
    dense_prim[index[i]] = prim[i];
}

/// Blocks of split_pool that fit on the device at once: more would start only as these end, with nothing left
/// for them to fetch.
unsigned pool_blocks() {
    static const unsigned blocks = resident_blocks(split_pool, kPoolWarps * kWarpWidth);
    return blocks;
}

}  // namespace

DeviceReferences presplit(const DeviceMeshView& mesh, DeviceReferences triangles, float beta,
                          const std::function<void()>& after_first_sync) {
    const std::int64_t m = static_cast<std::int64_t>(triangles.size());
    const double budget = std::floor(static_cast<double>(beta) * static_cast<double>(m));
    if (!(budget < static_cast<double>(kMaxReferences - m)))
        throw std::invalid_argument("split_budget: " + std::to_string(beta) +
                                    " would allow more than 2^30 references for " + std::to_string(m) + " triangles");
    const std::int64_t s_max = static_cast<std::int64_t>(budget);
    if (s_max <= 0) return triangles;
    cudaStream_t s = backend_stream();
    const UncheckedMesh unchecked = UncheckedMesh::of(mesh);

    // §5.2: the priorities over the grid the LBVH of the unsplit triangles would use.
    DeviceBuffer<Aabb> grid_bounds = centroid_bounds(triangles);
    DeviceBuffer<float> priority(m, "split priorities");
    // Counters: the largest priority's bits, the split task counter, the overflow count, the unused slots.
    DeviceBuffer<unsigned long long> counters(4, "split counters");
    check(cudaMemsetAsync(counters.data(), 0, counters.bytes(), s), "split counters");
    int* max_bits = reinterpret_cast<int*>(counters.data());
    priorities<<<blocks_for(m), kBlockSize, 0, s>>>(unchecked, triangles.prim.data(), m, grid_bounds.data(),
                                                    priority.data(), max_bits);
    check_launch("split priorities");
    DevicePrioritySums sums(priority.data(), m, s_max, max_bits);
    const SplitScale scale = split_scale(sums, s_max);
    after_first_sync();
    if (!(scale.d > 0.0)) return triangles;

    // s_t + 1 slots per triangle, laid out by a prefix sum: positions depend on the input alone. The search
    // counted the splits, so the total needs no trip to the host.
    const std::int64_t slots = m + scale.splits;
    DeviceBuffer<std::int64_t> offset(m + 1, "split slots");
    {
        DeviceBuffer<std::int64_t> counts(m + 1, "split slots");
        slot_counts<<<blocks_for(m + 1), kBlockSize, 0, s>>>(priority.data(), m, scale.d, s_max + 1, counts.data());
        check_launch("slot_counts");
        exclusive_sum(counts.data(), offset.data(), m + 1);
    }
    priority.reset();

    // §5.1: the split tasks, through the warps' pools; pieces a full pool could not keep run again. The box
    // array has room for the tree's boxes too (DeviceTree takes it over).
    DeviceReferences out;
    out.box = DeviceBuffer<Aabb>(2 * static_cast<std::size_t>(slots), "split reference boxes");
    out.prim = DeviceBuffer<std::int32_t>(slots, "split reference triangles");
    DeviceBuffer<std::int32_t> filled(slots, "split slots in use");
    check(cudaMemsetAsync(filled.data(), 0, filled.bytes(), s), "split slots in use");
    // Tasks in the overflow and the exchange own disjoint parts of the split forest, each with a split: at most
    // s_max together.
    DeviceBuffer<PoolTask> overflow, overflow_next(s_max, "split task overflow");
    unsigned long long* next = counters.data() + 1;
    auto* overflow_count = reinterpret_cast<std::int32_t*>(counters.data() + 2);
    unsigned long long* unused = counters.data() + 3;
    // The exchange's four counters, 128 bytes apart (each its own cache line), and a ready flag per chunk.
    constexpr std::size_t kLine = 16;
    const std::size_t chunks = static_cast<std::size_t>(s_max / kWarpWidth + 1);
    DeviceBuffer<unsigned long long> exchange_words(4 * kLine + (chunks + 1) / 2, "split task exchange");
    unsigned long long* x = exchange_words.data();
    TaskSource src{triangles.box.data(), triangles.prim.data(), offset.data(), nullptr, m};
    std::uint64_t* words = pinned_words() + kPinnedPresplit;
    while (true) {
        check(cudaMemsetAsync(next, 0, 2 * sizeof(unsigned long long), s), "split task counters");
        check(cudaMemsetAsync(x, 0, exchange_words.bytes(), s), "split task exchange");
        const TaskExchange exchange{overflow_next.data(), x, x + kLine, reinterpret_cast<std::int32_t*>(x + 4 * kLine),
                                    reinterpret_cast<std::int32_t*>(x + 2 * kLine),
                                    reinterpret_cast<std::int32_t*>(x + 3 * kLine)};
        split_pool<<<pool_blocks(), kPoolWarps * kWarpWidth, 0, s>>>(
            unchecked, grid_bounds.data(), src, next,
            {out.box.data(), out.prim.data(), filled.data(), overflow_next.data(), s_max, overflow_count, unused},
            exchange);
        check_launch("split_pool");
        check(cudaMemcpyAsync(words, counters.data() + 2, 2 * sizeof(unsigned long long), cudaMemcpyDeviceToHost, s),
              "reading the split task overflow");
        synchronize("reading the split task overflow");
        const auto pending = static_cast<std::int64_t>(words[0] & 0xffffffffu);
        if (pending == 0) break;
        overflow = std::move(overflow_next);
        overflow_next = DeviceBuffer<PoolTask>(s_max, "split task overflow");
        src = {nullptr, nullptr, nullptr, overflow.data() + (s_max - pending), pending};
    }
    triangles = DeviceReferences{};
    overflow.reset();
    overflow_next.reset();
    offset.reset();
    out.morton_bounds = std::move(grid_bounds);
    const std::int64_t reference_count = slots - static_cast<std::int64_t>(words[1]);
    if (reference_count == slots) return out;

    // Close the gaps that pieces too thin to cut left, keeping the order.
    DeviceBuffer<std::int32_t> index(slots, "split reference positions");
    exclusive_sum(filled.data(), index.data(), slots);
    DeviceBuffer<Aabb> dense_box(reference_count, "split reference boxes");
    DeviceBuffer<std::int32_t> dense_prim(reference_count, "split reference triangles");
    gather_filled<<<blocks_for(slots), kBlockSize, 0, s>>>(slots, filled.data(), index.data(), out.box.data(),
                                                           out.prim.data(), dense_box.data(), dense_prim.data());
    check_launch("gather_filled");
    check(cudaMemcpyAsync(out.box.data(), dense_box.data(), dense_box.bytes(), cudaMemcpyDeviceToDevice, s),
          "split reference boxes");
    out.prim = std::move(dense_prim);
    return out;
}

}  // namespace trbvh::cuda
