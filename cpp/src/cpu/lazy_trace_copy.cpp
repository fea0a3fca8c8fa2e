#include "cpu/lazy_trace_copy.hpp"

#include <algorithm>
#include <chrono>

#include "cpu/parallel.hpp"
#include "cpu/trace_copy.hpp"

namespace trbvh {

namespace {

/// dst[0, n) = src[0, n), in one contiguous block per thread (so that each thread faults in its own pages).
template <class T>
void parallel_copy(const T* src, std::size_t n, T* dst, int threads) {
    const std::int64_t count = static_cast<std::int64_t>(n);
#pragma omp parallel num_threads(threads)
    {
#ifdef _OPENMP
        const std::int64_t t = omp_get_thread_num(), nt = omp_get_num_threads();
#else
        const std::int64_t t = 0, nt = 1;
#endif
        std::copy(src + count * t / nt, src + count * (t + 1) / nt, dst + count * t / nt);
    }
}

}  // namespace

MeshView LazyTraceCopy::mesh() const {
    MeshView m;
    m.vertices = vertices.data();
    m.num_vertices = num_vertices;
    m.faces = faces.data();
    m.num_faces = faces.size() / 3;
    return m;
}

const TraceCopy& Bvh::trace() const {
    static const TraceCopy none;
    if (!lazy_trace) return none;
    LazyTraceCopy& lazy = *lazy_trace;
    std::call_once(lazy.once, [&] {
        const auto start = std::chrono::steady_clock::now();
        lazy.copy = cpu::make_trace_copy(*this, lazy.mesh(), lazy.threads);
        lazy.vertices = {};
        lazy.faces = {};
        lazy.ms.store(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count(),
                      std::memory_order_release);
    });
    return lazy.copy;
}

double Bvh::trace_copy_ms() const {
    return lazy_trace ? lazy_trace->ms.load(std::memory_order_acquire) : -1.0;
}

namespace cpu {

std::shared_ptr<LazyTraceCopy> keep_mesh_for_trace(const MeshView& mesh, int threads) {
    auto out = std::make_shared<LazyTraceCopy>();
    out->threads = threads;
    out->num_vertices = mesh.num_vertices;
    out->vertices.resize(3 * mesh.num_vertices);
    out->faces.resize(3 * mesh.num_faces);
    parallel_copy(mesh.vertices, 3 * mesh.num_vertices, out->vertices.data(), threads);
    parallel_copy(mesh.faces, 3 * mesh.num_faces, out->faces.data(), threads);
    return out;
}

}  // namespace cpu

}  // namespace trbvh
