#include "cpu/radix_sort.hpp"

#include <algorithm>

#include "cpu/parallel.hpp"

namespace trbvh::cpu {

namespace {

/// The first pass's digit: the top 12 varying bits, 4096 buckets whose counters per chunk stay in the L1 cache.
constexpr int kMsdBits = 12;
/// The digits within a bucket: 256 counters, cheap to clear for the small buckets most keys land in.
constexpr int kLocalDigitBits = 8;
/// Buckets and runs up to this size are sorted by insertion instead.
constexpr std::int64_t kInsertionMax = 32;

/// Stable insertion sort of keys[0, n) by the bits of `compared`, values alongside.
void insertion_sort(std::uint64_t* keys, std::int32_t* values, std::int64_t n, std::uint64_t compared) {
    for (std::int64_t i = 1; i < n; ++i) {
        const std::uint64_t key = keys[i];
        const std::int32_t value = values[i];
        std::int64_t j = i;
        for (; j > 0 && (keys[j - 1] & compared) > (key & compared); --j) {
            keys[j] = keys[j - 1];
            values[j] = values[j - 1];
        }
        keys[j] = key;
        values[j] = value;
    }
}

/// Sorts one bucket stably over bits [0, bits) (the bits above are equal in all its keys), from (keys, values)
/// into (out_keys, out_values); both pairs are scratch. LSD passes over the top 16 varying bits, then each run of
/// keys equal in those and above: insertion sort where short, the same again where long.
void sort_bucket(std::uint64_t* keys, std::int32_t* values, std::uint64_t* out_keys, std::int32_t* out_values,
                 std::int64_t n, int bits) {
    const std::uint64_t compared = bits >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << bits) - 1;
    std::uint64_t differ = 0;
    for (std::int64_t i = 1; i < n; ++i) differ |= keys[i] ^ keys[0];
    differ &= compared;
    if (n <= kInsertionMax || differ == 0) {
        std::copy(keys, keys + n, out_keys);
        std::copy(values, values + n, out_values);
        if (differ != 0) insertion_sort(out_keys, out_values, n, compared);
        return;
    }
    int top = 63;
    while (!((differ >> top) & 1)) --top;
    const int low = top + 1 > 2 * kLocalDigitBits ? top + 1 - 2 * kLocalDigitBits : 0;
    constexpr std::size_t kBuckets = std::size_t{1} << kLocalDigitBits;
    std::uint64_t* src_keys = keys;
    std::int32_t* src_values = values;
    std::uint64_t* dst_keys = out_keys;
    std::int32_t* dst_values = out_values;
    std::uint32_t offset[kBuckets];
    for (int shift = low; shift <= top; shift += kLocalDigitBits) {
        if (((differ >> shift) & (kBuckets - 1)) == 0) continue;
        std::fill(offset, offset + kBuckets, 0u);
        for (std::int64_t i = 0; i < n; ++i) ++offset[(src_keys[i] >> shift) & (kBuckets - 1)];
        std::uint32_t sum = 0;
        for (std::size_t d = 0; d < kBuckets; ++d) {
            const std::uint32_t count = offset[d];
            offset[d] = sum;
            sum += count;
        }
        for (std::int64_t i = 0; i < n; ++i) {
            const std::uint64_t key = src_keys[i];
            const std::uint32_t dst = offset[(key >> shift) & (kBuckets - 1)]++;
            dst_keys[dst] = key;
            dst_values[dst] = src_values[i];
        }
        std::swap(src_keys, dst_keys);
        std::swap(src_values, dst_values);
    }
    if (src_keys != out_keys) {
        std::copy(src_keys, src_keys + n, out_keys);
        std::copy(src_values, src_values + n, out_values);
    }
    if (low == 0 || (differ & ((std::uint64_t{1} << low) - 1)) == 0) return;
    // Runs of keys equal in bits [low, 64): sorted over the bits below.
    const std::uint64_t low_mask = (std::uint64_t{1} << low) - 1;
    for (std::int64_t begin = 0; begin < n;) {
        std::int64_t end = begin + 1;
        const std::uint64_t prefix = out_keys[begin] >> low;
        while (end < n && (out_keys[end] >> low) == prefix) ++end;
        const std::int64_t run = end - begin;
        if (run > kInsertionMax) {
            std::copy(out_keys + begin, out_keys + end, keys + begin);
            std::copy(out_values + begin, out_values + end, values + begin);
            sort_bucket(keys + begin, values + begin, out_keys + begin, out_values + begin, run, low);
        } else if (run > 1) {
            insertion_sort(out_keys + begin, out_values + begin, run, low_mask);
        }
        begin = end;
    }
}

}  // namespace

void radix_sort_pairs(NoInitVector<std::uint64_t>& keys, NoInitVector<std::int32_t>& values, int key_bits,
                      int threads) {
    const std::int64_t n = static_cast<std::int64_t>(keys.size());
    if (n < 2) return;
    const std::uint64_t key_mask = key_bits >= 64 ? ~std::uint64_t{0} : (std::uint64_t{1} << key_bits) - 1;
    // The bits in which some key differs from the first: the first pass splits on the top kMsdBits of them.
    std::uint64_t differ = 0;
    const std::uint64_t first = keys[0];
#pragma omp parallel for num_threads(threads) schedule(static) reduction(| : differ)
    for (std::int64_t i = 1; i < n; ++i) differ |= keys[i] ^ first;
    differ &= key_mask;
    if (differ == 0) return;  // all keys equal: the order stays
    int top = 63;
    while (!((differ >> top) & 1)) --top;
    const int shift = std::max(0, top + 1 - kMsdBits);
    const std::size_t buckets = std::size_t{1} << (top + 1 - shift);
    const std::uint64_t mask = buckets - 1;

    NoInitVector<std::uint64_t> keys_tmp(keys.size());
    NoInitVector<std::int32_t> values_tmp(values.size());
    const int chunks = threads;
    std::vector<std::size_t> histogram(static_cast<std::size_t>(chunks) * buckets);
    std::vector<std::size_t> bucket_start(buckets + 1);
    // First pass (most significant digit), stable: chunk c of the array counts and scatters its keys at
    // offsets ordered by (digit, chunk); the split depends only on n and `chunks`.
#pragma omp parallel num_threads(threads)
    {
#ifdef _OPENMP
        const int c = omp_get_thread_num();
        const int nc = omp_get_num_threads();
#else
        const int c = 0;
        const int nc = 1;
#endif
        for (int chunk = c; chunk < chunks; chunk += nc) {
            const std::int64_t begin = n * chunk / chunks, end = n * (chunk + 1) / chunks;
            std::size_t* h = &histogram[static_cast<std::size_t>(chunk) * buckets];
            std::fill(h, h + buckets, 0);
            for (std::int64_t i = begin; i < end; ++i) ++h[(keys[i] >> shift) & mask];
        }
#pragma omp barrier
#pragma omp single
        {
            std::size_t sum = 0;
            for (std::size_t d = 0; d < buckets; ++d) {
                bucket_start[d] = sum;
                for (int chunk = 0; chunk < chunks; ++chunk) {
                    std::size_t& slot = histogram[static_cast<std::size_t>(chunk) * buckets + d];
                    const std::size_t count = slot;
                    slot = sum;
                    sum += count;
                }
            }
            bucket_start[buckets] = sum;
        }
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
#pragma omp barrier
        // Then each bucket on its own, in the cache, back into keys and values: the lower digits.
#pragma omp for schedule(dynamic, 16)
        for (std::int64_t d = 0; d < static_cast<std::int64_t>(buckets); ++d) {
            const std::size_t begin = bucket_start[d], size = bucket_start[d + 1] - begin;
            if (size == 0) continue;
            sort_bucket(&keys_tmp[begin], &values_tmp[begin], &keys[begin], &values[begin],
                        static_cast<std::int64_t>(size), shift);
        }
    }
}

}  // namespace trbvh::cpu
