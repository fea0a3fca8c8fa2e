// Binding of the pre-split stage alone (paper §5), so that tests can look at the reference boxes it
// hands to the builder: presplit_references(vertices, faces, beta) -> (boxes (R, 2, 3), prim_ids (R,)).
#include <pybind11/numpy.h>

#include <cmath>
#include <string>

#include "bindings.hpp"
#include "cpu/parallel.hpp"
#include "cpu/presplit.hpp"
#include "cpu/triangle_references.hpp"

namespace py = pybind11;

namespace trbvh::python {

void bind_presplit(py::module_& m) {
    m.def(
        "presplit_references",
        [](const py::array_t<float, py::array::c_style | py::array::forcecast>& vertices,
           const py::array_t<std::int32_t, py::array::c_style | py::array::forcecast>& faces, float beta,
           int threads) {
            if (vertices.ndim() != 2 || vertices.shape(1) != 3)
                throw std::invalid_argument("vertices: expected shape (V, 3)");
            if (faces.ndim() != 2 || faces.shape(1) != 3) throw std::invalid_argument("faces: expected shape (F, 3)");
            if (!std::isfinite(beta) || beta < 0)
                throw std::invalid_argument("beta: must be a finite number >= 0, got " + std::to_string(beta));
            require_thread_count(threads);
            MeshView mesh;
            mesh.vertices = vertices.data();
            mesh.num_vertices = static_cast<std::size_t>(vertices.shape(0));
            mesh.faces = reinterpret_cast<const std::uint32_t*>(faces.data());
            mesh.num_faces = static_cast<std::size_t>(faces.shape(0));
            mesh.signed_faces = true;
            validate_mesh(mesh);
            cpu::References refs;
            {
                py::gil_scoped_release release;
                const int n = cpu::resolve_threads(threads);
                refs = cpu::triangle_references(mesh, n);
                if (beta > 0) refs = cpu::presplit(mesh, refs, beta, n);
            }
            const py::ssize_t r = static_cast<py::ssize_t>(refs.size());
            py::array_t<float> boxes({r, py::ssize_t{2}, py::ssize_t{3}});
            py::array_t<std::int32_t> prims(r);
            float* b = boxes.mutable_data();
            std::int32_t* p = prims.mutable_data();
            for (py::ssize_t i = 0; i < r; ++i) {
                const Aabb& box = refs.box[static_cast<std::size_t>(i)];
                *b++ = box.lo.x, *b++ = box.lo.y, *b++ = box.lo.z;
                *b++ = box.hi.x, *b++ = box.hi.y, *b++ = box.hi.z;
                p[i] = refs.prim[static_cast<std::size_t>(i)];
            }
            return py::make_tuple(boxes, prims);
        },
        py::arg("vertices"), py::arg("faces"), py::arg("beta"), py::arg("threads") = 0,
        "The references the builder receives after pre-splitting with budget beta (paper §5): boxes (R, 2, 3)\n"
        "float32 [min, max] and prim_ids (R,) int32, pieces of a triangle consecutive, triangles in order.");
}

}  // namespace trbvh::python
