#include <cstdint>
#include <mutex>

#include "cuda_check.hpp"
#include "device_build.hpp"
#include "device_memory.hpp"
#include "stream.hpp"

namespace trbvh::cuda {

namespace {

struct Backend {
    cudaStream_t stream = nullptr;
    cudaMemPool_t pool = nullptr;
};

// Created once and never destroyed: buffers freed at interpreter exit still find their stream.
Backend& backend() {
    static Backend* b = [] {
        auto* s = new Backend;
        int device = 0;
        check(cudaGetDevice(&device), "cudaGetDevice");
        check(cudaStreamCreateWithFlags(&s->stream, cudaStreamNonBlocking), "cudaStreamCreate");
        // A pool of the backend's own, so its settings and statistics concern trbvh alone.
        cudaMemPoolProps props{};
        props.allocType = cudaMemAllocationTypePinned;
        props.location.type = cudaMemLocationTypeDevice;
        props.location.id = device;
        check(cudaMemPoolCreate(&s->pool, &props), "cudaMemPoolCreate");
        // Keep freed memory in the pool between builds: a build then allocates without driver calls.
        std::uint64_t keep = UINT64_MAX;
        check(cudaMemPoolSetAttribute(s->pool, cudaMemPoolAttrReleaseThreshold, &keep), "cudaMemPoolSetAttribute");
        return s;
    }();
    return *b;
}

}  // namespace

cudaStream_t backend_stream() { return backend().stream; }

void* backend_stream_handle() { return backend().stream; }

void wait_for_stream(std::uintptr_t producer) {
    cudaStream_t s = producer == 1   ? cudaStreamLegacy
                     : producer == 2 ? cudaStreamPerThread
                                     : reinterpret_cast<cudaStream_t>(producer);
    cudaEvent_t ready;
    check(cudaEventCreateWithFlags(&ready, cudaEventDisableTiming), "cudaEventCreate");
    cudaError_t err = cudaEventRecord(ready, s);
    if (err == cudaSuccess) err = cudaStreamWaitEvent(backend_stream(), ready, 0);
    cudaEventDestroy(ready);
    check(err, "waiting for the input arrays' stream");
}

void synchronize(const char* what) { check(cudaStreamSynchronize(backend_stream()), what); }

std::uint64_t* pinned_words() {
    thread_local std::uint64_t* words = [] {
        void* p = nullptr;
        check(cudaMallocHost(&p, kPinnedWords * sizeof(std::uint64_t)), "cudaMallocHost");
        return static_cast<std::uint64_t*>(p);
    }();
    return words;
}

void* device_allocate(std::size_t bytes, const char* what) {
    void* p = nullptr;
    cudaError_t err = cudaMallocFromPoolAsync(&p, bytes, backend().pool, backend_stream());
    if (err == cudaErrorMemoryAllocation) {
        cudaGetLastError();
        throw OutOfDeviceMemory("CUDA out of memory: " + std::to_string(bytes) + " bytes for " + what);
    }
    check(err, what);
    return p;
}

void device_free(void* p) noexcept {
    if (p) cudaFreeAsync(p, backend_stream());
}

std::size_t device_memory_peak() {
    std::uint64_t v = 0;
    check(cudaMemPoolGetAttribute(backend().pool, cudaMemPoolAttrUsedMemHigh, &v), "cudaMemPoolGetAttribute");
    return static_cast<std::size_t>(v);
}

std::size_t device_memory_in_use() {
    std::uint64_t v = 0;
    check(cudaMemPoolGetAttribute(backend().pool, cudaMemPoolAttrUsedMemCurrent, &v), "cudaMemPoolGetAttribute");
    return static_cast<std::size_t>(v);
}

void reset_device_memory_peak() {
    std::uint64_t zero = 0;
    check(cudaMemPoolSetAttribute(backend().pool, cudaMemPoolAttrUsedMemHigh, &zero), "cudaMemPoolSetAttribute");
}

void release_cached_device_memory() {
    synchronize("releasing cached device memory");
    check(cudaMemPoolTrimTo(backend().pool, 0), "cudaMemPoolTrimTo");
}

}  // namespace trbvh::cuda
