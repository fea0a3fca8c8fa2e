// Binding of build() and the Bvh result. Arrays arrive already checked for dtype and shape by
// python/trbvh/_validate.py; values (finite coordinates, index range) are checked in C++.
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "trbvh/build.hpp"

namespace py = pybind11;

namespace trbvh::python {

namespace {

template <class T, class A>
py::array_t<T> to_array(const std::vector<T, A>& v) {
    py::array_t<T> out(static_cast<py::ssize_t>(v.size()));
    std::copy(v.begin(), v.end(), out.mutable_data());
    return out;
}

py::array_t<float> bounds_array(const Bvh& bvh) {
    py::array_t<float> out({static_cast<py::ssize_t>(bvh.num_nodes()), py::ssize_t{2}, py::ssize_t{3}});
    float* p = out.mutable_data();
    for (const Aabb& b : bvh.box) {
        *p++ = b.lo.x, *p++ = b.lo.y, *p++ = b.lo.z;
        *p++ = b.hi.x, *p++ = b.hi.y, *p++ = b.hi.z;
    }
    return out;
}

py::array_t<std::int32_t> children_array(const Bvh& bvh) {
    py::array_t<std::int32_t> out({static_cast<py::ssize_t>(bvh.num_nodes()), py::ssize_t{2}});
    std::int32_t* p = out.mutable_data();
    for (std::size_t i = 0; i < bvh.num_nodes(); ++i) *p++ = bvh.left[i], *p++ = bvh.right[i];
    return out;
}

MeshView mesh_view(const py::array_t<float, py::array::c_style>& vertices, const py::array& faces) {
    MeshView mesh;
    mesh.vertices = vertices.data();
    mesh.num_vertices = static_cast<std::size_t>(vertices.shape(0));
    mesh.faces = static_cast<const std::uint32_t*>(faces.data());
    mesh.num_faces = static_cast<std::size_t>(faces.shape(0));
    mesh.signed_faces = faces.dtype().kind() == 'i';
    return mesh;
}

}  // namespace

void bind_build(py::module_& m) {
    py::class_<Bvh>(m, "Bvh")
        .def("sah_cost", &Bvh::sah_cost)
        .def_property_readonly("num_nodes", &Bvh::num_nodes)
        .def_property_readonly("num_leaves", &Bvh::num_leaves)
        .def_property_readonly("num_references", [](const Bvh& b) { return b.prim_ids.size(); })
        .def_property_readonly("num_split_references", [](const Bvh& b) { return b.num_split_references; })
        .def_property_readonly("num_triangles", [](const Bvh& b) { return b.num_triangles; })
        .def_property_readonly("num_skipped", [](const Bvh& b) { return b.num_skipped; })
        .def_property_readonly("depth", &Bvh::depth)
        .def_property_readonly("builder", [](const Bvh& b) { return b.builder; })
        .def_property_readonly("stage_ms", [](const Bvh& b) { return b.stage_ms; })
        .def_property_readonly("trace_copy_ms", &Bvh::trace_copy_ms)
        .def("to_numpy", [](const Bvh& b) {
            py::dict d;
            d["bounds"] = bounds_array(b);
            d["children"] = children_array(b);
            d["prim_start"] = to_array(b.prim_start);
            d["prim_count"] = to_array(b.prim_count);
            d["prim_ids"] = to_array(b.prim_ids);
            return d;
        });

    m.def(
        "build",
        [](const py::array_t<float, py::array::c_style>& vertices, const py::array& faces, const std::string& builder,
           int treelet_size, int rounds, int gamma, int gamma_growth, float split_budget, float sbvh_alpha, float ci,
           float ct, int threads, const std::string& invalid) {
            if (vertices.ndim() != 2 || vertices.shape(1) != 3)
                throw std::invalid_argument("vertices: expected shape (V, 3)");
            if (faces.ndim() != 2 || faces.shape(1) != 3 || !(faces.flags() & py::array::c_style) ||
                faces.itemsize() != 4 || (faces.dtype().kind() != 'i' && faces.dtype().kind() != 'u'))
                throw std::invalid_argument("faces: expected a C-contiguous (F, 3) int32 or uint32 array");
            BuildConfig config;
            config.builder = parse_builder(builder);
            config.invalid = parse_invalid_triangles(invalid);
            config.treelet_size = treelet_size;
            config.rounds = rounds;
            config.gamma = gamma;
            config.gamma_growth = gamma_growth;
            config.split_budget = split_budget;
            config.sbvh_alpha = sbvh_alpha;
            config.sah.ci = ci;
            config.sah.ct = ct;
            config.threads = threads;
            MeshView mesh = mesh_view(vertices, faces);
            py::gil_scoped_release release;
            return build(mesh, config);
        },
        py::arg("vertices"), py::arg("faces"), py::arg("builder"), py::arg("treelet_size"), py::arg("rounds"),
        py::arg("gamma"), py::arg("gamma_growth"), py::arg("split_budget"), py::arg("sbvh_alpha"), py::arg("ci"),
        py::arg("ct"), py::arg("threads"), py::arg("invalid") = "raise");
}

}  // namespace trbvh::python
