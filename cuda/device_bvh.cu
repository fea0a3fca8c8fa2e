#include "cuda_check.hpp"
#include "device_bvh.hpp"
#include "stream.hpp"

namespace trbvh::cuda {

namespace {

template <class T>
void copy_down(T* dst, const DeviceBuffer<T>& src, std::size_t n, const char* what) {
    if (n == 0) return;
    check(cudaMemcpyAsync(dst, src.data(), n * sizeof(T), cudaMemcpyDeviceToHost, backend_stream()), what);
}

}  // namespace

void DeviceBvh::download(float* bounds, std::int32_t* left_out, std::int32_t* right_out,
                         std::int32_t* prim_start_out, std::int32_t* prim_count_out,
                         std::int32_t* prim_ids_out) const {
    static_assert(sizeof(Aabb) == 6 * sizeof(float), "Aabb is [lo, hi] of three floats each");
    if (num_nodes > 0)
        check(cudaMemcpyAsync(bounds, box.data(), num_nodes * sizeof(Aabb), cudaMemcpyDeviceToHost,
                              backend_stream()),
              "copying bounds to the host");
    copy_down(left_out, left, num_nodes, "copying children to the host");
    copy_down(right_out, right, num_nodes, "copying children to the host");
    copy_down(prim_start_out, prim_start, num_nodes, "copying prim_start to the host");
    copy_down(prim_count_out, prim_count, num_nodes, "copying prim_count to the host");
    copy_down(prim_ids_out, prim_ids, num_references, "copying prim_ids to the host");
    synchronize("copying the BVH to the host");
}

Bvh DeviceBvh::to_host() const {
    Bvh out;
    out.resize_nodes(num_nodes);
    out.prim_ids.resize(num_references);
    download(reinterpret_cast<float*>(out.box.data()), out.left.data(), out.right.data(), out.prim_start.data(),
             out.prim_count.data(), out.prim_ids.data());
    out.sah = sah;
    out.builder = builder;
    out.num_triangles = num_triangles;
    out.num_split_references = num_split_references;
    out.stage_ms = stage_ms;
    return out;
}

}  // namespace trbvh::cuda
