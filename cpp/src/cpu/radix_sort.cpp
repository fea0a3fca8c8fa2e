#include "cpu/radix_sort.hpp"

#include <algorithm>

#include "cpu/parallel.hpp"

namespace trbvh::cpu {

namespace {

constexpr int kDigitBits = 11;
constexpr std::size_t kBuckets = std::size_t{1} << kDigitBits;

}  // namespace

void radix_sort_pairs(std::vector<std::uint64_t>& keys, std::vector<std::int32_t>& values, int key_bits,
                      int threads) {
    const std::int64_t n = static_cast<std::int64_t>(keys.size());
    if (n < 2) return;
    std::vector<std::uint64_t> keys_tmp(keys.size());
    std::vector<std::int32_t> values_tmp(values.size());
    const int chunks = threads;
    std::vector<std::size_t> histogram(static_cast<std::size_t>(chunks) * kBuckets);

    for (int shift = 0; shift < key_bits; shift += kDigitBits) {
        std::fill(histogram.begin(), histogram.end(), 0);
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
                std::size_t* h = &histogram[static_cast<std::size_t>(chunk) * kBuckets];
                for (std::int64_t i = begin; i < end; ++i) ++h[(keys[i] >> shift) & (kBuckets - 1)];
            }
#pragma omp barrier
#pragma omp single
            {
                // Exclusive prefix over (digit, chunk): digit-major keeps the sort stable.
                std::size_t sum = 0;
                for (std::size_t d = 0; d < kBuckets; ++d)
                    for (int chunk = 0; chunk < chunks; ++chunk) {
                        std::size_t& slot = histogram[static_cast<std::size_t>(chunk) * kBuckets + d];
                        std::size_t count = slot;
                        slot = sum;
                        sum += count;
                    }
            }
            for (int chunk = c; chunk < chunks; chunk += nc) {
                const std::int64_t begin = n * chunk / chunks, end = n * (chunk + 1) / chunks;
                std::size_t* h = &histogram[static_cast<std::size_t>(chunk) * kBuckets];
                for (std::int64_t i = begin; i < end; ++i) {
                    std::size_t dst = h[(keys[i] >> shift) & (kBuckets - 1)]++;
                    keys_tmp[dst] = keys[i];
                    values_tmp[dst] = values[i];
                }
            }
        }
        keys.swap(keys_tmp);
        values.swap(values_tmp);
    }
}

}  // namespace trbvh::cpu
