#include <cub/device/device_radix_sort.cuh>

#include "cuda_check.hpp"
#include "radix_sort.cuh"
#include "stream.hpp"

namespace trbvh::cuda {

std::size_t radix_sort_pairs(DeviceBuffer<std::uint64_t>& keys, DeviceBuffer<std::int32_t>& values, int key_bits) {
    const int n = static_cast<int>(keys.size());
    if (n < 2) return 0;
    DeviceBuffer<std::uint64_t> keys_alt(keys.size(), "radix sort keys");
    DeviceBuffer<std::int32_t> values_alt(values.size(), "radix sort values");
    cub::DoubleBuffer<std::uint64_t> k(keys.data(), keys_alt.data());
    cub::DoubleBuffer<std::int32_t> v(values.data(), values_alt.data());
    std::size_t temp_bytes = 0;
    check(cub::DeviceRadixSort::SortPairs(nullptr, temp_bytes, k, v, n, 0, key_bits, backend_stream()),
          "cub::DeviceRadixSort::SortPairs");
    DeviceBuffer<unsigned char> temp(temp_bytes, "radix sort temporaries");
    check(cub::DeviceRadixSort::SortPairs(temp.data(), temp_bytes, k, v, n, 0, key_bits, backend_stream()),
          "cub::DeviceRadixSort::SortPairs");
    if (k.Current() != keys.data()) std::swap(keys, keys_alt);
    if (v.Current() != values.data()) std::swap(values, values_alt);
    return keys_alt.bytes() + values_alt.bytes() + temp.bytes();
}

}  // namespace trbvh::cuda
