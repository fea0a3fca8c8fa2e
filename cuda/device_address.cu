#include "device_address.hpp"

#include <cuda_runtime.h>

#include <stdexcept>
#include <string>

#include "cuda_check.hpp"

namespace trbvh::cuda {

void require_device_readable(const void* p, std::size_t rows, const char* name) {
    if (rows == 0) return;
    cudaPointerAttributes attr;
    const cudaError_t err = cudaPointerGetAttributes(&attr, p);
    if (err != cudaSuccess) {
        cudaGetLastError();
        throw std::invalid_argument(std::string(name) + ": not a CUDA device address");
    }
    int device = 0;
    check(cudaGetDevice(&device), "cudaGetDevice");
    if (attr.type == cudaMemoryTypeUnregistered)
        throw std::invalid_argument(std::string(name) + ": the address is host memory, not device memory");
    if (attr.type == cudaMemoryTypeDevice && attr.device != device)
        throw std::invalid_argument(std::string(name) + ": the array lives on CUDA device " +
                                    std::to_string(attr.device) + ", the backend runs on device " +
                                    std::to_string(device));
}

}  // namespace trbvh::cuda
