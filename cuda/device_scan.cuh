// Prefix sums on the backend's stream through CUB's device scan (CCCL), with the scratch memory CUB asks for
// allocated and freed around each call.
#pragma once

#include <cub/device/device_scan.cuh>
#include <cuda/functional>

#include <cstdint>

#include "cuda_check.hpp"
#include "device_memory.hpp"
#include "stream.hpp"

namespace trbvh::cuda {

/// out[i] = in[0] + ... + in[i - 1] (out[0] = 0), for i < n.
template <class In, class Out>
void exclusive_sum(const In* in, Out* out, std::int64_t n) {
    std::size_t bytes = 0;
    check(cub::DeviceScan::ExclusiveSum(nullptr, bytes, in, out, n, backend_stream()), "cub::DeviceScan");
    DeviceBuffer<unsigned char> temp(bytes, "scan temporaries");
    check(cub::DeviceScan::ExclusiveSum(temp.data(), bytes, in, out, n, backend_stream()), "cub::DeviceScan");
}

/// out[i] = in[0] + ... + in[i], for i < n.
template <class In, class Out>
void inclusive_sum(const In* in, Out* out, std::int64_t n) {
    std::size_t bytes = 0;
    check(cub::DeviceScan::InclusiveSum(nullptr, bytes, in, out, n, backend_stream()), "cub::DeviceScan");
    DeviceBuffer<unsigned char> temp(bytes, "scan temporaries");
    check(cub::DeviceScan::InclusiveSum(temp.data(), bytes, in, out, n, backend_stream()), "cub::DeviceScan");
}

/// data[i] = max(init, data[0], ..., data[i - 1]), in place, for i < n.
template <class T>
void exclusive_max_in_place(T* data, T init, std::int64_t n) {
    std::size_t bytes = 0;
    check(cub::DeviceScan::ExclusiveScan(nullptr, bytes, data, ::cuda::maximum<>{}, init, n, backend_stream()),
          "cub::DeviceScan");
    DeviceBuffer<unsigned char> temp(bytes, "scan temporaries");
    check(cub::DeviceScan::ExclusiveScan(temp.data(), bytes, data, ::cuda::maximum<>{}, init, n, backend_stream()),
          "cub::DeviceScan");
}

}  // namespace trbvh::cuda
