// Binding of the ray queries (trbvh/trace.hpp). python/trbvh/hits.py checks dtypes and shapes first and
// gives the arrays here as float32 views; these checks only guard the memory the C++ side reads.
#include <pybind11/numpy.h>

#include <string>

#include "bindings.hpp"
#include "trbvh/trace.hpp"

namespace py = pybind11;

namespace trbvh::python {

namespace {

/// Float stride of a float32 array's first axis; the last axis must be contiguous. Strides of axes of
/// length 0 or 1 are never used, whatever numpy gives them.
std::size_t row_stride(const py::array& a, const char* name) {
    if (a.dtype().kind() != 'f' || a.itemsize() != 4) throw std::invalid_argument(std::string(name) + ": expected float32");
    if (a.shape(0) == 0) return 0;
    if (a.ndim() == 2 && a.strides(1) != 4) throw std::invalid_argument(std::string(name) + ": rows must be contiguous");
    if (a.shape(0) == 1) return 0;
    if (a.strides(0) < 0 || a.strides(0) % 4 != 0) throw std::invalid_argument(std::string(name) + ": unsupported strides");
    return static_cast<std::size_t>(a.strides(0) / 4);
}

RaysView rays_view(const py::array& origins, const py::array& directions, const py::array& tmin,
                   const py::array& tmax) {
    if (origins.ndim() != 2 || origins.shape(1) != 3) throw std::invalid_argument("origins: expected shape (N, 3)");
    const py::ssize_t n = origins.shape(0);
    if (directions.ndim() != 2 || directions.shape(0) != n || directions.shape(1) != 3)
        throw std::invalid_argument("directions: expected shape (N, 3) with N as in origins");
    if (tmin.ndim() != 1 || tmin.shape(0) != n) throw std::invalid_argument("tmin: expected shape (N,)");
    if (tmax.ndim() != 1 || tmax.shape(0) != n) throw std::invalid_argument("tmax: expected shape (N,)");
    RaysView rays;
    rays.count = static_cast<std::size_t>(n);
    rays.origins = static_cast<const float*>(origins.data());
    rays.directions = static_cast<const float*>(directions.data());
    rays.origin_stride = row_stride(origins, "origins");
    rays.direction_stride = row_stride(directions, "directions");
    rays.tmin = static_cast<const float*>(tmin.data());
    rays.tmax = static_cast<const float*>(tmax.data());
    rays.tmin_stride = row_stride(tmin, "tmin");
    rays.tmax_stride = row_stride(tmax, "tmax");
    return rays;
}

}  // namespace

void bind_trace(py::module_& m) {
    m.def(
        "intersect",
        [](const Bvh& bvh, const py::array& origins, const py::array& directions, const py::array& tmin,
           const py::array& tmax, int threads, bool count_steps) -> py::tuple {
            const RaysView rays = rays_view(origins, directions, tmin, tmax);
            const auto n = static_cast<py::ssize_t>(rays.count);
            py::array_t<float> t(n), u(n), v(n);
            py::array_t<std::int32_t> prim(n), steps(count_steps ? n : 0);
            const HitsView hits{t.mutable_data(), prim.mutable_data(), u.mutable_data(), v.mutable_data(),
                                count_steps ? steps.mutable_data() : nullptr};
            {
                py::gil_scoped_release release;
                intersect(bvh, rays, hits, threads);
            }
            if (count_steps) return py::make_tuple(t, prim, u, v, steps);
            return py::make_tuple(t, prim, u, v);
        },
        py::arg("bvh"), py::arg("origins"), py::arg("directions"), py::arg("tmin"), py::arg("tmax"),
        py::arg("threads"), py::arg("count_steps") = false,
        "Closest hits: (t, prim, u, v) arrays, and the traversal steps per ray when count_steps.");

    m.def(
        "occluded",
        [](const Bvh& bvh, const py::array& origins, const py::array& directions, const py::array& tmin,
           const py::array& tmax, int threads) {
            const RaysView rays = rays_view(origins, directions, tmin, tmax);
            py::array_t<bool> out(static_cast<py::ssize_t>(rays.count));
            static_assert(sizeof(bool) == sizeof(std::uint8_t), "numpy bool is one byte");
            auto* o = reinterpret_cast<std::uint8_t*>(out.mutable_data());
            {
                py::gil_scoped_release release;
                occluded(bvh, rays, o, threads);
            }
            return out;
        },
        py::arg("bvh"), py::arg("origins"), py::arg("directions"), py::arg("tmin"), py::arg("tmax"),
        py::arg("threads"), "Any hit: a bool array.");
}

}  // namespace trbvh::python
