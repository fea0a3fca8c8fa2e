// Device memory for the CUDA backend, stream-ordered (cudaMallocAsync on the backend's stream, from the
// device's default memory pool). This header needs no CUDA headers, so host code (the Python bindings)
// can hold device buffers.
#pragma once

#include <cstddef>
#include <cstdint>
#include <utility>

namespace trbvh::cuda {

/// Allocates `bytes` on the backend's stream; throws OutOfDeviceMemory (a std::bad_alloc) naming `what`.
void* device_allocate(std::size_t bytes, const char* what);
/// Returns memory from device_allocate to the pool, ordered after the work already on the stream.
void device_free(void* p) noexcept;

/// Peak bytes in use from the pool since the last reset, and bytes in use now.
std::size_t device_memory_peak();
std::size_t device_memory_in_use();
void reset_device_memory_peak();
/// Gives memory the pool holds but nothing uses back to the driver.
void release_cached_device_memory();

/// An owning array of T in device memory. Move-only.
template <class T>
class DeviceBuffer {
public:
    DeviceBuffer() = default;
    DeviceBuffer(std::size_t n, const char* what)
        : data_(n ? static_cast<T*>(device_allocate(n * sizeof(T), what)) : nullptr), size_(n) {}
    ~DeviceBuffer() { device_free(data_); }
    DeviceBuffer(DeviceBuffer&& o) noexcept : data_(std::exchange(o.data_, nullptr)), size_(std::exchange(o.size_, 0)) {}
    DeviceBuffer& operator=(DeviceBuffer&& o) noexcept {
        if (this != &o) {
            device_free(data_);
            data_ = std::exchange(o.data_, nullptr);
            size_ = std::exchange(o.size_, 0);
        }
        return *this;
    }
    DeviceBuffer(const DeviceBuffer&) = delete;
    DeviceBuffer& operator=(const DeviceBuffer&) = delete;

    T* data() const { return data_; }
    std::size_t size() const { return size_; }
    std::size_t bytes() const { return size_ * sizeof(T); }
    void reset() { *this = DeviceBuffer(); }

private:
    T* data_ = nullptr;
    std::size_t size_ = 0;
};

}  // namespace trbvh::cuda
