// CUDA errors as C++ exceptions: out-of-memory as std::bad_alloc (pybind11 turns it into MemoryError),
// every other error as std::runtime_error naming the call that failed. Host-only header.
#pragma once

#include <cuda_runtime.h>

#include <new>
#include <stdexcept>
#include <string>

namespace trbvh::cuda {

/// Out of device memory; what() says how much was asked for and what for.
class OutOfDeviceMemory : public std::bad_alloc {
public:
    explicit OutOfDeviceMemory(std::string message) : message_(std::move(message)) {}
    const char* what() const noexcept override { return message_.c_str(); }

private:
    std::string message_;
};

/// Throws when `err` is not cudaSuccess. Errors that leave the context usable are cleared first, so the
/// process can go on building after the exception.
inline void check(cudaError_t err, const char* what) {
    if (err == cudaSuccess) return;
    cudaGetLastError();
    if (err == cudaErrorMemoryAllocation)
        throw OutOfDeviceMemory(std::string("CUDA out of memory in ") + what);
    throw std::runtime_error(std::string("CUDA error in ") + what + ": " + cudaGetErrorName(err) + " (" +
                             cudaGetErrorString(err) + ")");
}

/// Checks the launch of the kernel just issued (bad configuration, missing device code).
inline void check_launch(const char* kernel) { check(cudaGetLastError(), kernel); }

}  // namespace trbvh::cuda
