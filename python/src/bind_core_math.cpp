// Bindings of the shared core math and the CPU radix sort, so tests can check them against straightforward
// Python references.
#include <algorithm>
#include <string>

#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "cpu/morton_codes.hpp"
#include "cpu/radix_sort.hpp"
#include "trbvh/core/karras_hierarchy.hpp"
#include "trbvh/config.hpp"
#include "trbvh/core/split.hpp"

namespace py = pybind11;

namespace trbvh::python {

void bind_core_math(py::module_& m) {
    m.def(
        "morton_codes",
        [](const py::array_t<float, py::array::c_style | py::array::forcecast>& points, std::array<float, 3> lo,
           std::array<float, 3> hi, const std::string& method) {
            if (points.ndim() != 2 || points.shape(1) != 3)
                throw std::invalid_argument("points: expected shape (N, 3)");
            if (method != "fastest" && method != "portable")
                throw std::invalid_argument("method: expected 'fastest' or 'portable', got '" + method + "'");
            const py::ssize_t n = points.shape(0);
            py::array_t<std::uint64_t> out(n);
            cpu::morton_codes_of_points(points.data(), n, {{lo[0], lo[1], lo[2]}, {hi[0], hi[1], hi[2]}},
                                        out.mutable_data(),
                                        method == "fastest" ? cpu::MortonMethod::Fastest : cpu::MortonMethod::Portable);
            return out;
        },
        py::arg("points"), py::arg("lo"), py::arg("hi"), py::arg("method") = "fastest",
        "60-bit Morton codes of points on the 2^20-per-axis grid over [lo, hi] (paper §3.1), as the CPU build "
        "computes them: 'fastest' with BMI2's bit deposit where morton_uses_pdep(), 'portable' by shifts and masks.");
    m.def("morton_uses_pdep", &cpu::morton_uses_pdep,
          "Whether the CPU build's Morton codes take BMI2's bit deposit on this processor.");
    m.def(
        "cube_root",
        [](const py::array_t<float, py::array::c_style | py::array::forcecast>& x) {
            py::array_t<float> out(x.size());
            for (py::ssize_t i = 0; i < x.size(); ++i) out.mutable_data()[i] = cube_root(x.data()[i]);
            return out;
        },
        py::arg("x"), "The pre-split priorities' cube root (core/split.hpp), element by element; 0 for x <= 0.");
    m.def(
        "karras_children",
        [](const py::array_t<std::uint64_t, py::array::c_style | py::array::forcecast>& sorted_keys) {
            if (sorted_keys.ndim() != 1) throw std::invalid_argument("sorted_keys: expected a 1-D array");
            const std::int64_t m = sorted_keys.shape(0);
            if (m > kMaxKarrasKeys)
                throw std::invalid_argument("sorted_keys: more than 2^30 keys (" + std::to_string(m) + ")");
            const std::int64_t internal = m > 0 ? m - 1 : 0;
            py::array_t<std::int32_t> left(internal), right(internal);
            for (std::int64_t i = 0; i < internal; ++i) {
                const KarrasNode node = karras_internal_node(sorted_keys.data(), static_cast<std::int32_t>(m),
                                                             static_cast<std::int32_t>(i));
                left.mutable_data()[i] = node.left;
                right.mutable_data()[i] = node.right;
            }
            return py::make_tuple(left, right);
        },
        py::arg("sorted_keys"),
        "Children of every internal node by Karras 2012's node by node search (the CUDA backend's), leaves from m-1.");
    m.def(
        "radix_sort_pairs",
        [](const py::array_t<std::uint64_t, py::array::c_style | py::array::forcecast>& keys,
           const py::array_t<std::int32_t, py::array::c_style | py::array::forcecast>& values, int key_bits,
           int threads) {
            if (keys.ndim() != 1 || values.ndim() != 1 || keys.shape(0) != values.shape(0))
                throw std::invalid_argument("keys, values: expected two 1-D arrays of one length");
            if (key_bits < 1 || key_bits > 64) throw std::invalid_argument("key_bits: expected 1 to 64");
            if (threads < 1) throw std::invalid_argument("threads: expected >= 1");
            require_thread_count(threads);
            const std::size_t n = static_cast<std::size_t>(keys.shape(0));
            NoInitVector<std::uint64_t> k(keys.data(), keys.data() + n);
            NoInitVector<std::int32_t> v(values.data(), values.data() + n);
            {
                py::gil_scoped_release release;
                cpu::radix_sort_pairs(k, v, key_bits, threads);
            }
            py::array_t<std::uint64_t> out_keys(static_cast<py::ssize_t>(n));
            py::array_t<std::int32_t> out_values(static_cast<py::ssize_t>(n));
            std::copy(k.begin(), k.end(), out_keys.mutable_data());
            std::copy(v.begin(), v.end(), out_values.mutable_data());
            return py::make_tuple(out_keys, out_values);
        },
        py::arg("keys"), py::arg("values"), py::arg("key_bits"), py::arg("threads"),
        "The CPU builds' stable radix sort (stage 2): keys ascending over their low key_bits bits, values alongside.");
    m.def(
        "split_tasks",
        [](const py::array_t<float, py::array::c_style | py::array::forcecast>& triangles,
           const py::array_t<float, py::array::c_style | py::array::forcecast>& boxes,
           const py::array_t<std::int32_t, py::array::c_style | py::array::forcecast>& splits,
           std::array<float, 3> grid_lo, std::array<float, 3> grid_hi, bool whole) {
            if (triangles.ndim() != 3 || triangles.shape(1) != 3 || triangles.shape(2) != 3)
                throw std::invalid_argument("triangles: expected shape (N, 3, 3)");
            const py::ssize_t n = triangles.shape(0);
            if (boxes.ndim() != 3 || boxes.shape(0) != n || boxes.shape(1) != 2 || boxes.shape(2) != 3)
                throw std::invalid_argument("boxes: expected shape (N, 2, 3), one box per triangle");
            if (splits.ndim() != 1 || splits.shape(0) != n)
                throw std::invalid_argument("splits: expected shape (N,), one count per triangle");
            const MortonGrid grid = morton_grid({{grid_lo[0], grid_lo[1], grid_lo[2]}, {grid_hi[0], grid_hi[1], grid_hi[2]}});
            py::array_t<bool> holds(n), cut(n);
            py::array_t<float> pieces({n, py::ssize_t{2}, py::ssize_t{2}, py::ssize_t{3}});
            py::array_t<std::int32_t> piece_splits({n, py::ssize_t{2}});
            const float* t = triangles.data();
            const float* b = boxes.data();
            for (py::ssize_t i = 0; i < n; ++i) {
                const Vec3 v0{t[9 * i], t[9 * i + 1], t[9 * i + 2]}, v1{t[9 * i + 3], t[9 * i + 4], t[9 * i + 5]},
                    v2{t[9 * i + 6], t[9 * i + 7], t[9 * i + 8]};
                const SplitTask task{{{b[6 * i], b[6 * i + 1], b[6 * i + 2]}, {b[6 * i + 3], b[6 * i + 4], b[6 * i + 5]}},
                                     static_cast<std::int32_t>(i), splits.data()[i]};
                holds.mutable_data()[i] = box_holds_triangle(v0, v1, v2, task.box);
                if (whole && !holds.data()[i])
                    throw std::invalid_argument("boxes: box " + std::to_string(i) + " does not hold its whole triangle");
                SplitTask first{}, second{};
                cut.mutable_data()[i] = task.splits > 0 && (whole ? split_whole_triangle_task(grid, v0, v1, v2, task,
                                                                                             first, second)
                                                                  : split_task(grid, v0, v1, v2, task, first, second));
                const SplitTask* both[2] = {&first, &second};
                for (int j = 0; j < 2; ++j) {
                    const Aabb& box = both[j]->box;
                    const float corners[6] = {box.lo.x, box.lo.y, box.lo.z, box.hi.x, box.hi.y, box.hi.z};
                    std::copy(corners, corners + 6, pieces.mutable_data() + 12 * i + 6 * j);
                    piece_splits.mutable_data()[2 * i + j] = both[j]->splits;
                }
            }
            return py::make_tuple(holds, cut, pieces, piece_splits);
        },
        py::arg("triangles"), py::arg("boxes"), py::arg("splits"), py::arg("grid_lo"), py::arg("grid_hi"),
        py::arg("whole") = false,
        "One split task of §5.1 per triangle (core/split.hpp) on the Morton grid over [grid_lo, grid_hi] (doubled "
        "centroids): (holds, cut, pieces (N, 2, 2, 3), splits (N, 2)), where holds says whether the box holds the "
        "whole triangle. whole=True takes split_whole_triangle_task (every box must hold its triangle), else "
        "split_task, which clips the triangle to the box.");
}

}  // namespace trbvh::python
