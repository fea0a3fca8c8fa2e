#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include "cuda_check.hpp"
#include "device_scan.cuh"
#include "launch.cuh"
#include "morton_codes.cuh"
#include "presplit.cuh"
#include "stream.hpp"
#include "trbvh/core/split.hpp"
#include "trbvh/core/split_scale.hpp"
#include "trbvh/core/warp.hpp"

namespace trbvh::cuda {

namespace {

/// As on the CPU: no more references than the intermediate tree's int32 node ids can number.
constexpr std::int64_t kMaxReferences = std::int64_t{1} << 30;

struct MeshPointers {
    const float* vertices;
    const std::uint32_t* faces;

    __device__ Vec3 vertex(std::uint32_t v) const {
        const float* p = vertices + 3 * static_cast<std::size_t>(v);
        return {p[0], p[1], p[2]};
    }
    __device__ void triangle(std::int32_t prim, Vec3& a, Vec3& b, Vec3& c) const {
        const std::uint32_t* f = faces + 3 * static_cast<std::int64_t>(prim);
        a = vertex(f[0]);
        b = vertex(f[1]);
        c = vertex(f[2]);
    }
};

__global__ void priorities(MeshPointers mesh, const std::int32_t* prim, std::int64_t m, const Aabb* grid_bounds,
                           float* priority) {
    const std::int64_t t = blockIdx.x * static_cast<std::int64_t>(blockDim.x) + threadIdx.x;
    if (t >= m) return;
    Vec3 a, b, c;
    mesh.triangle(prim[t], a, b, c);
    priority[t] = split_priority(morton_grid(*grid_bounds), a, b, c);
}

// §5.1's parallel reductions over the priorities. Each is an integer sum or a maximum, exact in any order.
__global__ void max_priority_kernel(const float* priority, std::int64_t m, int* out) {
    int best = 0;  // priorities are >= +0, whose bit patterns order as ints
    for (std::int64_t t = blockIdx.x * static_cast<std::int64_t>(blockDim.x) + threadIdx.x; t < m;
         t += static_cast<std::int64_t>(gridDim.x) * blockDim.x)
        best = max(best, __float_as_int(priority[t]));
    for (int offset = 16; offset >= 1; offset /= 2) best = max(best, __shfl_xor_sync(0xffffffffu, best, offset));
    if ((threadIdx.x & 31) == 0) atomicMax(out, best);
}

struct FixedPointTerm {
    const float* priority;
    int e_max;
    __device__ unsigned long long operator()(std::int64_t t) const { return priority_fixed_point(priority[t], e_max); }
};

struct SplitCountTerm {
    const float* priority;
    double d;
    std::int64_t cap;
    __device__ unsigned long long operator()(std::int64_t t) const {
        return static_cast<unsigned long long>(split_count(d, priority[t], cap));
    }
};

template <class Term>
__global__ void sum_terms(std::int64_t m, Term term, unsigned long long* out) {
    unsigned long long sum = 0;
    for (std::int64_t t = blockIdx.x * static_cast<std::int64_t>(blockDim.x) + threadIdx.x; t < m;
         t += static_cast<std::int64_t>(gridDim.x) * blockDim.x)
        sum += term(t);
    for (int offset = 16; offset >= 1; offset /= 2) sum += __shfl_xor_sync(0xffffffffu, sum, offset);
    if ((threadIdx.x & 31) == 0 && sum != 0) atomicAdd(out, sum);
}

unsigned reduction_blocks(std::int64_t m) {
    const unsigned b = blocks_for(static_cast<std::size_t>(m));
    return b == 0 ? 1u : (b < 1024u ? b : 1024u);
}

/// The sums split_scale (core/split_scale.hpp) asks for, each a reduction on the GPU read back at once.
class Reducer {
public:
    Reducer(const float* priority, std::int64_t m, std::int64_t s_max)
        : priority_(priority), m_(m), s_max_(s_max), result_(1, "split reductions") {}

    float max_priority() {
        check(cudaMemsetAsync(result_.data(), 0, sizeof(unsigned long long), backend_stream()), "split reductions");
        max_priority_kernel<<<reduction_blocks(m_), kBlockSize, 0, backend_stream()>>>(
            priority_, m_, reinterpret_cast<int*>(result_.data()));
        check_launch("max_priority");
        const unsigned long long bits = read();
        float p;
        const int low = static_cast<int>(bits & 0xffffffffu);
        std::memcpy(&p, &low, sizeof(p));
        return p;
    }

    double priority_sum(int e_max) {
        return std::ldexp(static_cast<double>(sum(FixedPointTerm{priority_, e_max})), e_max - 32);
    }

    /// Σ min(⌊D·p_t⌋, s_max + 1).
    std::int64_t total_splits(double d) {
        return static_cast<std::int64_t>(sum(SplitCountTerm{priority_, d, s_max_ + 1}));
    }

private:
    template <class Term>
    unsigned long long sum(Term term) {
        check(cudaMemsetAsync(result_.data(), 0, sizeof(unsigned long long), backend_stream()), "split reductions");
        sum_terms<<<reduction_blocks(m_), kBlockSize, 0, backend_stream()>>>(m_, term, result_.data());
        check_launch("sum_terms");
        return read();
    }

    unsigned long long read() {
        unsigned long long v = 0;
        check(cudaMemcpyAsync(&v, result_.data(), sizeof(v), cudaMemcpyDeviceToHost, backend_stream()),
              "reading a split reduction");
        synchronize("reading a split reduction");
        return v;
    }

    const float* priority_;
    std::int64_t m_, s_max_;
    DeviceBuffer<unsigned long long> result_;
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
    PoolTask* overflow;
    std::int32_t* overflow_count;

    __device__ void emit(std::int32_t pos, const Aabb& b, std::int32_t p) const {
        box[pos] = b;
        prim[pos] = p;
        filled[pos] = 1;
    }
};

/// §5.1's per-warp pool of split tasks in shared memory.
__global__ void __launch_bounds__(kPoolWarps * kWarpWidth)
    split_pool(MeshPointers mesh, const Aabb* grid_bounds, TaskSource src, unsigned long long* next, SplitOutput out) {
    __shared__ PoolTask pools[kPoolWarps][kPoolCapacity];
    PoolTask* pool = pools[threadIdx.x / kWarpWidth];
    const unsigned lane = threadIdx.x % kWarpWidth;
    const unsigned lower = (1u << lane) - 1u;
    const MortonGrid grid = morton_grid(*grid_bounds);
    int size = 0;  // the same in every lane
    bool source_left = true;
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
            PoolTask t;
            bool push = false;
            if (i < src.count) {
                if (src.tasks) {
                    t = src.tasks[i];
                    push = true;
                } else {
                    const auto pos = static_cast<std::int32_t>(src.offset[i]);
                    const auto splits = static_cast<std::int32_t>(src.offset[i + 1] - src.offset[i] - 1);
                    if (splits == 0) {
                        out.emit(pos, src.box[i], src.prim[i]);
                    } else {
                        t = {{src.box[i], src.prim[i], splits}, pos};
                        push = true;
                    }
                }
            }
            const unsigned pushing = __ballot_sync(0xffffffffu, push);
            if (push) pool[size + __popc(pushing & lower)] = t;
            size += __popc(pushing);
            __syncwarp();
            continue;
        }
        if (size == 0) return;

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
            if (split_task(grid, a, b, c, mine.task, piece[0].task, piece[1].task)) {
                piece[0].pos = mine.pos;
                piece[1].pos = mine.pos + piece[0].task.splits + 1;
                for (int j = 0; j < 2; ++j) {
                    if (piece[j].task.splits == 0)
                        out.emit(piece[j].pos, piece[j].task.box, piece[j].task.prim);
                    else
                        push[j] = true;
                }
            } else {
                out.emit(mine.pos, mine.task.box, mine.task.prim);  // too thin to cut: its splits go unused
            }
        }
        const unsigned first = __ballot_sync(0xffffffffu, push[0]);
        const unsigned second = __ballot_sync(0xffffffffu, push[1]);
        const int pieces = __popc(first) + __popc(second);
        PoolTask* dst = pool + size;
        if (size + pieces > kPoolCapacity) {
            // A full pool hands its new pieces to the next launch.
            int base = 0;
            if (lane == 0 && pieces > 0) base = atomicAdd(out.overflow_count, pieces);
            dst = out.overflow + __shfl_sync(0xffffffffu, base, 0);
        } else {
            size += pieces;
        }
        if (push[0]) dst[__popc(first & lower)] = piece[0];
        if (push[1]) dst[__popc(first) + __popc(second & lower)] = piece[1];
        __syncwarp();
    }
}

__global__ void gather_filled(std::int64_t slots, const std::int32_t* filled, const std::int32_t* index, const Aabb* box,
                              const std::int32_t* prim, Aabb* dense_box, std::int32_t* dense_prim) {
    const std::int64_t i = blockIdx.x * static_cast<std::int64_t>(blockDim.x) + threadIdx.x;
    if (i >= slots || !filled[i]) return;
    dense_box[index[i]] = box[i];
    dense_prim[index[i]] = prim[i];
}

template <class T>
T read_one(const T* device_value, const char* what) {
    T v;
    check(cudaMemcpyAsync(&v, device_value, sizeof(T), cudaMemcpyDeviceToHost, backend_stream()), what);
    synchronize(what);
    return v;
}

unsigned pool_blocks() {
    static const unsigned blocks = [] {
        int device = 0, sms = 0;
        check(cudaGetDevice(&device), "cudaGetDevice");
        check(cudaDeviceGetAttribute(&sms, cudaDevAttrMultiProcessorCount, device), "cudaDeviceGetAttribute");
        return static_cast<unsigned>(sms) * 8u;
    }();
    return blocks;
}

}  // namespace

DeviceReferences presplit(const DeviceMeshView& mesh, DeviceReferences triangles, float beta) {
    const std::int64_t m = static_cast<std::int64_t>(triangles.size());
    const double budget = std::floor(static_cast<double>(beta) * static_cast<double>(m));
    if (!(budget < static_cast<double>(kMaxReferences - m)))
        throw std::invalid_argument("split_budget: " + std::to_string(beta) +
                                    " would allow more than 2^30 references for " + std::to_string(m) + " triangles");
    const std::int64_t s_max = static_cast<std::int64_t>(budget);
    if (s_max <= 0) return triangles;
    cudaStream_t s = backend_stream();
    const MeshPointers mesh_ptrs{mesh.vertices, mesh.faces};

    // §5.2: the priorities over the grid the LBVH of the unsplit triangles would use.
    DeviceBuffer<Aabb> grid_bounds = centroid_bounds(triangles);
    DeviceBuffer<float> priority(m, "split priorities");
    priorities<<<blocks_for(m), kBlockSize, 0, s>>>(mesh_ptrs, triangles.prim.data(), m, grid_bounds.data(),
                                                    priority.data());
    check_launch("split priorities");
    Reducer reduce(priority.data(), m, s_max);
    const double d = split_scale(reduce, s_max).d;
    if (!(d > 0.0)) return triangles;

    // s_t + 1 slots per triangle, laid out by a prefix sum: positions depend on the input alone.
    DeviceBuffer<std::int64_t> offset(m + 1, "split slots");
    {
        DeviceBuffer<std::int64_t> counts(m + 1, "split slots");
        slot_counts<<<blocks_for(m + 1), kBlockSize, 0, s>>>(priority.data(), m, d, s_max + 1, counts.data());
        check_launch("slot_counts");
        exclusive_sum(counts.data(), offset.data(), m + 1);
    }
    priority.reset();
    const std::int64_t slots = read_one(offset.data() + m, "reading the split slot count");

    // §5.1: the split tasks, through the warps' pools; pieces a full pool could not keep run again.
    DeviceBuffer<Aabb> box(slots, "split reference boxes");
    DeviceBuffer<std::int32_t> prim(slots, "split reference triangles");
    DeviceBuffer<std::int32_t> filled(slots, "split slots in use");
    check(cudaMemsetAsync(filled.data(), 0, filled.bytes(), s), "split slots in use");
    // Tasks in the overflow own disjoint parts of the split forest, each with a split: at most s_max.
    DeviceBuffer<PoolTask> overflow, overflow_next(s_max, "split task overflow");
    DeviceBuffer<unsigned long long> next(1, "split task counter");
    DeviceBuffer<std::int32_t> overflow_count(1, "split task overflow");
    DeviceBuffer<std::int32_t> index(slots, "split reference positions");
    TaskSource src{triangles.box.data(), triangles.prim.data(), offset.data(), nullptr, m};
    std::int32_t reference_count = 0;
    while (true) {
        check(cudaMemsetAsync(next.data(), 0, next.bytes(), s), "split task counter");
        check(cudaMemsetAsync(overflow_count.data(), 0, overflow_count.bytes(), s), "split task overflow");
        split_pool<<<pool_blocks(), kPoolWarps * kWarpWidth, 0, s>>>(
            mesh_ptrs, grid_bounds.data(), src, next.data(),
            {box.data(), prim.data(), filled.data(), overflow_next.data(), overflow_count.data()});
        check_launch("split_pool");
        exclusive_sum(filled.data(), index.data(), slots);
        std::int32_t host[3];
        check(cudaMemcpyAsync(&host[0], overflow_count.data(), sizeof(std::int32_t), cudaMemcpyDeviceToHost, s),
              "reading the split task overflow");
        check(cudaMemcpyAsync(&host[1], index.data() + (slots - 1), sizeof(std::int32_t), cudaMemcpyDeviceToHost, s),
              "reading the split reference count");
        check(cudaMemcpyAsync(&host[2], filled.data() + (slots - 1), sizeof(std::int32_t), cudaMemcpyDeviceToHost, s),
              "reading the split reference count");
        synchronize("reading the split reference count");
        reference_count = host[1] + host[2];
        if (host[0] == 0) break;
        overflow = std::move(overflow_next);
        overflow_next = DeviceBuffer<PoolTask>(s_max, "split task overflow");
        src = {nullptr, nullptr, nullptr, overflow.data(), host[0]};
    }

    // Close the gaps that pieces too thin to cut left, keeping the order, into a box array with room for
    // the tree's boxes too (DeviceTree takes it over).
    triangles = DeviceReferences{};
    overflow.reset();
    overflow_next.reset();
    offset.reset();
    DeviceReferences out;
    out.morton_bounds = std::move(grid_bounds);
    out.box = DeviceBuffer<Aabb>(2 * static_cast<std::size_t>(reference_count), "split reference boxes");
    out.prim = DeviceBuffer<std::int32_t>(reference_count, "split reference triangles");
    gather_filled<<<blocks_for(slots), kBlockSize, 0, s>>>(slots, filled.data(), index.data(), box.data(), prim.data(),
                                                           out.box.data(), out.prim.data());
    check_launch("gather_filled");
    return out;
}

}  // namespace trbvh::cuda
