// Bindings of the shared core math, so tests can check it against straightforward Python references.
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "trbvh/core/morton.hpp"

namespace py = pybind11;

namespace trbvh::python {

void bind_core_math(py::module_& m) {
    m.def(
        "morton_codes",
        [](const py::array_t<float, py::array::c_style | py::array::forcecast>& points, std::array<float, 3> lo,
           std::array<float, 3> hi) {
            if (points.ndim() != 2 || points.shape(1) != 3)
                throw std::invalid_argument("points: expected shape (N, 3)");
            const MortonGrid grid = morton_grid({{lo[0], lo[1], lo[2]}, {hi[0], hi[1], hi[2]}});
            const py::ssize_t n = points.shape(0);
            py::array_t<std::uint64_t> out(n);
            const float* p = points.data();
            std::uint64_t* o = out.mutable_data();
            for (py::ssize_t i = 0; i < n; ++i) o[i] = morton_code(grid, {p[3 * i], p[3 * i + 1], p[3 * i + 2]});
            return out;
        },
        py::arg("points"), py::arg("lo"), py::arg("hi"),
        "60-bit Morton codes of points on the 2^20-per-axis grid over [lo, hi] (paper §3.1).");
}

}  // namespace trbvh::python
