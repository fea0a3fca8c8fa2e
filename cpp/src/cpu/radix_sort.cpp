#include "cpu/radix_sort.hpp"

#include <algorithm>

#include "cpu/parallel.hpp"

namespace trbvh::cpu {

namespace {

/// The widest digit: 4096 counters per chunk stay in the L1 cache, and 60-bit Morton codes take 5 passes.
constexpr int kMaxDigitBits = 12;

}  // namespace

void radix_sort_pairs(NoInitVector<std::uint64_t>& keys, NoInitVector<std::int32_t>& values, int key_bits,
                      int threads) {
    const std::int64_t n = static_cast<std::int64_t>(keys.size());
    if (n < 2) return;
    // The fewest passes of at most kMaxDigitBits, the bits spread evenly over them.
    const int passes = (key_bits + kMaxDigitBits - 1) / kMaxDigitBits;
    const int digit_bits = (key_bits + passes - 1) / passes;
    const std::size_t buckets = std::size_t{1} << digit_bits;
    NoInitVector<std::uint64_t> keys_tmp(keys.size());
    NoInitVector<std::int32_t> values_tmp(values.size());
    const int chunks = threads;
    std::vector<std::size_t> histogram(static_cast<std::size_t>(chunks) * buckets);

    for (int shift = 0; shift < key_bits; shift += digit_bits) {
        const std::uint64_t mask = buckets - 1;
        bool one_bucket = false;
#pragma omp parallel num_threads(threads)
        {
#ifdef _OPENMP
            const int c = omp_get_thread_num();
            const int nc = omp_get_num_threads();
#else
            const int c = 0;
            const int nc = 1;
#endif
            // Chunk c of the array is owned by thread c; the split depends only on n and `chunks`.
            for (int chunk = c; chunk < chunks; chunk += nc) {
                const std::int64_t begin = n * chunk / chunks, end = n * (chunk + 1) / chunks;
                std::size_t* h = &histogram[static_cast<std::size_t>(chunk) * buckets];
                std::fill(h, h + buckets, 0);
                for (std::int64_t i = begin; i < end; ++i) ++h[(keys[i] >> shift) & mask];
            }
#pragma omp barrier
#pragma omp single
            {
                // Exclusive prefix over (digit, chunk): digit-major keeps the sort stable.
                std::size_t sum = 0;
                for (std::size_t d = 0; d < buckets; ++d) {
                    const std::size_t digit_start = sum;
                    for (int chunk = 0; chunk < chunks; ++chunk) {
                        std::size_t& slot = histogram[static_cast<std::size_t>(chunk) * buckets + d];
                        std::size_t count = slot;
                        slot = sum;
                        sum += count;
                    }
                    // Every key has this digit: the pass would leave the order as it is.
                    if (sum - digit_start == static_cast<std::size_t>(n)) one_bucket = true;
                }
            }
            if (!one_bucket) {
                for (int chunk = c; chunk < chunks; chunk += nc) {
                    const std::int64_t begin = n * chunk / chunks, end = n * (chunk + 1) / chunks;
                    std::size_t* h = &histogram[static_cast<std::size_t>(chunk) * buckets];
                    for (std::int64_t i = begin; i < end; ++i) {
                        const std::uint64_t key = keys[i];
                        const std::size_t dst = h[(key >> shift) & mask]++;
                        keys_tmp[dst] = key;
                        values_tmp[dst] = values[i];
                    }
                }
            }
        }
        if (one_bucket) continue;
        keys.swap(keys_tmp);
        values.swap(values_tmp);
    }
}

}  // namespace trbvh::cpu
