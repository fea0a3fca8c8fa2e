// Binding of the CUDA backend (cuda/): builds from host (numpy) or device arrays, the device-resident
// DeviceBvh, DLPack views of device arrays, and the backend's memory statistics. Without CUDA compiled
// in nothing is registered; python/trbvh/_cuda.py then explains why device="cuda" is unavailable.
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include "bindings.hpp"

#ifdef TRBVH_HAS_CUDA
#include <cstring>
#include <stdexcept>
#include <vector>

#include "device_build.hpp"
#endif

namespace py = pybind11;

namespace trbvh::python {

#ifdef TRBVH_HAS_CUDA

namespace {

BuildConfig gpu_config(const std::string& builder, int treelet_size, int rounds, int gamma, int gamma_growth,
                       float split_budget, float ci, float ct) {
    BuildConfig config;
    config.builder = parse_builder(builder);
    config.treelet_size = treelet_size;
    config.rounds = rounds;
    config.gamma = gamma;
    config.gamma_growth = gamma_growth;
    config.split_budget = split_budget;
    config.sah.ci = ci;
    config.sah.ct = ct;
    return config;
}

py::dict device_bvh_arrays(const cuda::DeviceBvh& b) {
    const auto n = static_cast<py::ssize_t>(b.num_nodes);
    py::array_t<float> bounds({n, py::ssize_t{2}, py::ssize_t{3}});
    py::array_t<std::int32_t> children({n, py::ssize_t{2}});
    py::array_t<std::int32_t> prim_start(n), prim_count(n), prim_ids(static_cast<py::ssize_t>(b.num_references));
    std::vector<std::int32_t> left(b.num_nodes), right(b.num_nodes);
    {
        py::gil_scoped_release release;
        b.download(bounds.mutable_data(), left.data(), right.data(), prim_start.mutable_data(),
                   prim_count.mutable_data(), prim_ids.mutable_data());
    }
    std::int32_t* c = children.mutable_data();
    for (std::size_t i = 0; i < b.num_nodes; ++i) *c++ = left[i], *c++ = right[i];
    py::dict d;
    d["bounds"] = bounds;
    d["children"] = children;
    d["prim_start"] = prim_start;
    d["prim_count"] = prim_count;
    d["prim_ids"] = prim_ids;
    return d;
}

// The DLPack ABI (dlpack.h, version 0.8 and later; the legacy unversioned capsule "dltensor").
struct DLDevice {
    std::int32_t device_type;
    std::int32_t device_id;
};
struct DLDataType {
    std::uint8_t code;
    std::uint8_t bits;
    std::uint16_t lanes;
};
struct DLTensor {
    void* data;
    DLDevice device;
    std::int32_t ndim;
    DLDataType dtype;
    std::int64_t* shape;
    std::int64_t* strides;
    std::uint64_t byte_offset;
};
struct DLManagedTensor {
    DLTensor dl_tensor;
    void* manager_ctx;
    void (*deleter)(DLManagedTensor*);
};

/// What a "dltensor" capsule describes: (data address, device type, device id, shape, strides or None,
/// dtype code, bits, lanes). The capsule keeps ownership; the caller keeps it alive while the memory is used.
py::tuple dlpack_view(const py::capsule& capsule) {
    if (std::strcmp(capsule.name(), "dltensor") != 0)
        throw std::invalid_argument("expected an unconsumed DLPack capsule named 'dltensor'");
    const auto* managed = static_cast<const DLManagedTensor*>(capsule.get_pointer());
    const DLTensor& t = managed->dl_tensor;
    py::tuple shape(t.ndim);
    for (int k = 0; k < t.ndim; ++k) shape[k] = t.shape[k];
    py::object strides = py::none();
    if (t.strides) {
        py::tuple s(t.ndim);
        for (int k = 0; k < t.ndim; ++k) s[k] = t.strides[k];
        strides = s;
    }
    const auto address = reinterpret_cast<std::uintptr_t>(t.data) + static_cast<std::uintptr_t>(t.byte_offset);
    return py::make_tuple(address, t.device.device_type, t.device.device_id, shape, strides, t.dtype.code, t.dtype.bits,
                          t.dtype.lanes);
}

}  // namespace

void bind_gpu_trace(py::module_& m);  // bind_gpu_trace.cpp

void bind_cuda(py::module_& m) {
    bind_gpu_trace(m);
    py::class_<cuda::DeviceBvh>(m, "DeviceBvh")
        .def("sah_cost", [](const cuda::DeviceBvh& b) { return b.to_host().sah_cost(); })
        .def_property_readonly("num_nodes", [](const cuda::DeviceBvh& b) { return b.num_nodes; })
        .def_property_readonly("num_leaves", [](const cuda::DeviceBvh& b) { return b.to_host().num_leaves(); })
        .def_property_readonly("num_references", [](const cuda::DeviceBvh& b) { return b.num_references; })
        .def_property_readonly("num_split_references", [](const cuda::DeviceBvh& b) { return b.num_split_references; })
        .def_property_readonly("num_triangles", [](const cuda::DeviceBvh& b) { return b.num_triangles; })
        .def_property_readonly("depth", [](const cuda::DeviceBvh& b) { return b.to_host().depth(); })
        .def_property_readonly("builder", [](const cuda::DeviceBvh& b) { return b.builder; })
        .def_property_readonly("stage_ms", [](const cuda::DeviceBvh& b) { return b.stage_ms; })
        .def_property_readonly("peak_device_bytes", [](const cuda::DeviceBvh& b) { return b.peak_device_bytes; })
        .def_property_readonly("peak_working_bytes", [](const cuda::DeviceBvh& b) { return b.peak_working_bytes; })
        .def_property_readonly(
            "trace", [](const cuda::DeviceBvh& b) -> const cuda::DeviceTrace& { return b.trace(); },
            py::return_value_policy::reference_internal,
            "The trace copy the ray queries read (made at the first call, from the mesh the build kept).")
        .def_property_readonly("trace_copy_ms", &cuda::DeviceBvh::trace_copy_ms,
                               "GPU ms that making the trace copy took; negative until a ray query made it.")
        .def("to_numpy", &device_bvh_arrays);

    m.def(
        "build_cuda_host",
        [](const py::array_t<float, py::array::c_style>& vertices, const py::array& faces, const std::string& builder,
           int treelet_size, int rounds, int gamma, int gamma_growth, float split_budget, float ci, float ct) {
            if (vertices.ndim() != 2 || vertices.shape(1) != 3)
                throw std::invalid_argument("vertices: expected shape (V, 3)");
            if (faces.ndim() != 2 || faces.shape(1) != 3 || !(faces.flags() & py::array::c_style) ||
                faces.itemsize() != 4 || (faces.dtype().kind() != 'i' && faces.dtype().kind() != 'u'))
                throw std::invalid_argument("faces: expected a C-contiguous (F, 3) int32 or uint32 array");
            const BuildConfig config = gpu_config(builder, treelet_size, rounds, gamma, gamma_growth, split_budget, ci, ct);
            MeshView mesh;
            mesh.vertices = vertices.data();
            mesh.num_vertices = static_cast<std::size_t>(vertices.shape(0));
            mesh.faces = static_cast<const std::uint32_t*>(faces.data());
            mesh.num_faces = static_cast<std::size_t>(faces.shape(0));
            mesh.signed_faces = faces.dtype().kind() == 'i';
            py::gil_scoped_release release;
            return cuda::build(mesh, config);
        },
        py::arg("vertices"), py::arg("faces"), py::arg("builder"), py::arg("treelet_size"), py::arg("rounds"),
        py::arg("gamma"), py::arg("gamma_growth"), py::arg("split_budget"), py::arg("ci"), py::arg("ct"),
        "Uploads numpy vertices (V, 3) float32 and faces (F, 3) int32/uint32 once and builds on the GPU.");

    m.def(
        "build_cuda_device",
        [](std::uintptr_t vertices, std::size_t num_vertices, std::uintptr_t faces, std::size_t num_faces,
           bool signed_faces, std::uintptr_t stream, const std::string& builder, int treelet_size, int rounds,
           int gamma, int gamma_growth, float split_budget, float ci, float ct) {
            const BuildConfig config = gpu_config(builder, treelet_size, rounds, gamma, gamma_growth, split_budget, ci, ct);
            cuda::DeviceMeshView mesh{reinterpret_cast<const float*>(vertices), num_vertices,
                                      reinterpret_cast<const std::uint32_t*>(faces), num_faces, signed_faces, stream};
            py::gil_scoped_release release;
            return cuda::build(mesh, config);
        },
        py::arg("vertices"), py::arg("num_vertices"), py::arg("faces"), py::arg("num_faces"), py::arg("signed_faces"),
        py::arg("stream"), py::arg("builder"), py::arg("treelet_size"), py::arg("rounds"), py::arg("gamma"),
        py::arg("gamma_growth"), py::arg("split_budget"), py::arg("ci"), py::arg("ct"),
        "Builds on the GPU from C-contiguous device arrays given by address (no host copy). `stream` is the "
        "producer's stream as __cuda_array_interface__ gives it, 0 for none.");

    m.def("dlpack_view", &dlpack_view, py::arg("capsule"));
    m.def("cuda_wait_for_stream", &cuda::wait_for_stream, py::arg("stream"),
          "Orders the next build after the work issued so far on `stream` (a __cuda_array_interface__ stream).");
    m.def("cuda_stream", []() { return reinterpret_cast<std::uintptr_t>(cuda::backend_stream_handle()); },
          "The handle of the stream the CUDA backend runs on (for __dlpack__(stream=...)).");
    m.def("cuda_memory", []() {
        py::dict d;
        d["peak_bytes"] = cuda::device_memory_peak();
        d["in_use_bytes"] = cuda::device_memory_in_use();
        return d;
    });
    m.def("cuda_reset_peak_memory", &cuda::reset_device_memory_peak);
    m.def("cuda_release_memory", &cuda::release_cached_device_memory,
          "Returns the memory the backend's pool keeps for later builds to the driver.");
}

#else

void bind_cuda(py::module_&) {}

#endif

}  // namespace trbvh::python
