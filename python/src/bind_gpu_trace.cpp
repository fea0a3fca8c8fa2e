// Binding of the ray queries on the GPU (cuda/device_trace.hpp): the device trace copy of a BVH (a device
// build's own, or a CPU build's uploaded), queries over rays already in device memory (by address: CuPy,
// PyTorch, DLPack; python/trbvh/_cuda_trace.py checks them) and over numpy rays, uploaded and hits copied back.
// Registered by bind_cuda() when CUDA is compiled in.
#include <pybind11/numpy.h>

#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>

#include "bindings.hpp"

#ifdef TRBVH_HAS_CUDA
#include <cuda_runtime.h>

#include "cuda_check.hpp"
#include "device_trace.hpp"
#include "stream.hpp"

namespace py = pybind11;

namespace trbvh::python {

namespace {

template <class T>
T* address(std::uintptr_t a) {
    return reinterpret_cast<T*>(a);
}

/// Numpy rays in device memory for one query: origins and directions (N, 3) float32 C-contiguous; tmin and tmax
/// each a Python float (one value for all) or a contiguous (N,) float32 array.
struct UploadedRays {
    cuda::DeviceBuffer<float> origins, directions, tmin, tmax;
    cuda::DeviceRays view;

    UploadedRays(const py::array& o, const py::array& d, const py::object& lo, const py::object& hi) {
        const auto n = static_cast<std::size_t>(o.shape(0));
        view.count = n;
        origins = put(o, 3 * n, "uploading ray origins");
        directions = put(d, 3 * n, "uploading ray directions");
        view.origins = origins.data();
        view.directions = directions.data();
        interval_end(lo, n, tmin, view.tmin, view.tmin_stride, view.tmin_value, "uploading tmin");
        interval_end(hi, n, tmax, view.tmax, view.tmax_stride, view.tmax_value, "uploading tmax");
    }

private:
    static cuda::DeviceBuffer<float> put(const py::array& a, std::size_t floats, const char* what) {
        cuda::DeviceBuffer<float> b(floats, what);
        if (floats)
            cuda::check(cudaMemcpyAsync(b.data(), a.data(), b.bytes(), cudaMemcpyHostToDevice, cuda::backend_stream()),
                        what);
        return b;
    }
    static void interval_end(const py::object& x, std::size_t n, cuda::DeviceBuffer<float>& buffer, const float*& ptr,
                             std::size_t& stride, float& value, const char* what) {
        if (py::isinstance<py::array>(x)) {
            buffer = put(x.cast<py::array>(), n, what);
            ptr = buffer.data();
            stride = 1;
        } else {
            value = x.cast<float>();
        }
    }
};

void require_host_rays(const py::array& o, const py::array& d) {
    const auto ok = [](const py::array& a) {
        return a.ndim() == 2 && a.shape(1) == 3 && a.dtype().kind() == 'f' && a.itemsize() == 4 &&
               (a.flags() & py::array::c_style);
    };
    if (!ok(o)) throw std::invalid_argument("origins: expected a C-contiguous (N, 3) float32 array");
    if (!ok(d) || d.shape(0) != o.shape(0))
        throw std::invalid_argument("directions: expected a C-contiguous (N, 3) float32 array with N as in origins");
}

template <class T>
void copy_down(py::array_t<T>& dst, const cuda::DeviceBuffer<T>& src) {
    if (src.size())
        cuda::check(cudaMemcpyAsync(dst.mutable_data(), src.data(), src.bytes(), cudaMemcpyDeviceToHost,
                                    cuda::backend_stream()),
                    "copying hits to the host");
}

cuda::DeviceRays device_rays(std::uintptr_t origins, std::size_t origin_stride, std::uintptr_t directions,
                             std::size_t direction_stride, std::size_t count, std::uintptr_t tmin,
                             std::size_t tmin_stride, float tmin_value, std::uintptr_t tmax, std::size_t tmax_stride,
                             float tmax_value) {
    cuda::DeviceRays r;
    r.origins = address<const float>(origins);
    r.directions = address<const float>(directions);
    r.origin_stride = origin_stride;
    r.direction_stride = direction_stride;
    r.count = count;
    r.tmin = address<const float>(tmin);
    r.tmax = address<const float>(tmax);
    r.tmin_stride = tmin_stride;
    r.tmax_stride = tmax_stride;
    r.tmin_value = tmin_value;
    r.tmax_value = tmax_value;
    return r;
}

}  // namespace

void bind_gpu_trace(py::module_& m) {
    py::class_<cuda::DeviceTrace>(m, "DeviceTrace")
        .def_property_readonly("num_nodes", [](const cuda::DeviceTrace& t) { return t.nodes.size(); })
        .def_property_readonly("num_references", [](const cuda::DeviceTrace& t) { return t.triangles.size(); })
        .def_property_readonly("bytes", [](const cuda::DeviceTrace& t) { return t.bytes(); });

    m.def(
        "gpu_upload_trace",
        [](const Bvh& bvh) {
            py::gil_scoped_release release;
            return cuda::upload_trace(bvh);
        },
        py::arg("bvh"), "Uploads the trace copy of a CPU-built BVH to the GPU.");

    m.def(
        "gpu_intersect",
        [](const cuda::DeviceTrace& trace, std::uintptr_t origins, std::size_t origin_stride, std::uintptr_t directions,
           std::size_t direction_stride, std::size_t count, std::uintptr_t tmin, std::size_t tmin_stride,
           float tmin_value, std::uintptr_t tmax, std::size_t tmax_stride, float tmax_value, std::uintptr_t t,
           std::uintptr_t prim, std::uintptr_t u, std::uintptr_t v, std::uintptr_t steps) {
            const cuda::DeviceRays rays = device_rays(origins, origin_stride, directions, direction_stride, count, tmin,
                                                      tmin_stride, tmin_value, tmax, tmax_stride, tmax_value);
            const cuda::DeviceHits hits{address<float>(t), address<std::int32_t>(prim), address<float>(u),
                                        address<float>(v), address<std::int32_t>(steps)};
            py::gil_scoped_release release;
            return cuda::intersect(trace, rays, hits);
        },
        py::arg("trace"), py::arg("origins"), py::arg("origin_stride"), py::arg("directions"),
        py::arg("direction_stride"), py::arg("count"), py::arg("tmin"), py::arg("tmin_stride"), py::arg("tmin_value"),
        py::arg("tmax"), py::arg("tmax_stride"), py::arg("tmax_value"), py::arg("t"), py::arg("prim"), py::arg("u"),
        py::arg("v"), py::arg("steps"),
        "Closest hits of rays in device memory (addresses; strides in floats; tmin/tmax address 0 for the value) "
        "into device arrays (steps 0 for none); returns the kernel's GPU time in ms.");

    m.def(
        "gpu_occluded",
        [](const cuda::DeviceTrace& trace, std::uintptr_t origins, std::size_t origin_stride, std::uintptr_t directions,
           std::size_t direction_stride, std::size_t count, std::uintptr_t tmin, std::size_t tmin_stride,
           float tmin_value, std::uintptr_t tmax, std::size_t tmax_stride, float tmax_value, std::uintptr_t out) {
            const cuda::DeviceRays rays = device_rays(origins, origin_stride, directions, direction_stride, count, tmin,
                                                      tmin_stride, tmin_value, tmax, tmax_stride, tmax_value);
            py::gil_scoped_release release;
            return cuda::occluded(trace, rays, address<std::uint8_t>(out));
        },
        py::arg("trace"), py::arg("origins"), py::arg("origin_stride"), py::arg("directions"),
        py::arg("direction_stride"), py::arg("count"), py::arg("tmin"), py::arg("tmin_stride"), py::arg("tmin_value"),
        py::arg("tmax"), py::arg("tmax_stride"), py::arg("tmax_value"), py::arg("out"),
        "Any hit of rays in device memory into a device array of bytes; returns the kernel's GPU time in ms.");

    m.def(
        "gpu_intersect_host",
        [](const cuda::DeviceTrace& trace, const py::array& origins, const py::array& directions,
           const py::object& tmin, const py::object& tmax, bool count_steps) -> py::tuple {
            require_host_rays(origins, directions);
            const auto n = static_cast<py::ssize_t>(origins.shape(0));
            py::array_t<float> t(n), u(n), v(n);
            py::array_t<std::int32_t> prim(n), steps(count_steps ? n : 0);
            float ms = 0.0f;
            {
                UploadedRays rays(origins, directions, tmin, tmax);
                py::gil_scoped_release release;
                const std::size_t m = rays.view.count;
                cuda::DeviceBuffer<float> dt(m, "hits.t"), du(m, "hits.u"), dv(m, "hits.v");
                cuda::DeviceBuffer<std::int32_t> dprim(m, "hits.prim"), dsteps(count_steps ? m : 0, "hits.steps");
                ms = cuda::intersect(trace, rays.view, {dt.data(), dprim.data(), du.data(), dv.data(),
                                                        count_steps ? dsteps.data() : nullptr});
                copy_down(t, dt);
                copy_down(prim, dprim);
                copy_down(u, du);
                copy_down(v, dv);
                copy_down(steps, dsteps);
                cuda::synchronize("copying hits to the host");
            }
            if (count_steps) return py::make_tuple(py::make_tuple(t, prim, u, v, steps), ms);
            return py::make_tuple(py::make_tuple(t, prim, u, v), ms);
        },
        py::arg("trace"), py::arg("origins"), py::arg("directions"), py::arg("tmin"), py::arg("tmax"),
        py::arg("count_steps"),
        "Closest hits of numpy rays (uploaded, hits copied back): ((t, prim, u, v[, steps]), kernel ms).");

    m.def(
        "gpu_occluded_host",
        [](const cuda::DeviceTrace& trace, const py::array& origins, const py::array& directions,
           const py::object& tmin, const py::object& tmax) -> py::tuple {
            require_host_rays(origins, directions);
            py::array_t<bool> out(origins.shape(0));
            float ms = 0.0f;
            {
                UploadedRays rays(origins, directions, tmin, tmax);
                py::gil_scoped_release release;
                cuda::DeviceBuffer<std::uint8_t> dout(rays.view.count, "occluded");
                ms = cuda::occluded(trace, rays.view, dout.data());
                if (dout.size())
                    cuda::check(cudaMemcpyAsync(out.mutable_data(), dout.data(), dout.bytes(), cudaMemcpyDeviceToHost,
                                                cuda::backend_stream()),
                                "copying occluded to the host");
                cuda::synchronize("copying occluded to the host");
            }
            return py::make_tuple(out, ms);
        },
        py::arg("trace"), py::arg("origins"), py::arg("directions"), py::arg("tmin"), py::arg("tmax"),
        "Any hit of numpy rays: (bool array, kernel ms).");
}

}  // namespace trbvh::python

#endif
