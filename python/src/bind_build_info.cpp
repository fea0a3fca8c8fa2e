// trbvh._core.build_info() and cuda_available(): what was compiled in and what this machine offers.
#include <pybind11/stl.h>

#include "bindings.hpp"
#include "trbvh/config.hpp"
#include "trbvh/mesh.hpp"

#ifdef TRBVH_HAS_CUDA
#include "device_query.hpp"
#endif
#ifdef _OPENMP
#include <omp.h>
#endif

namespace py = pybind11;

namespace trbvh::python {

void bind_build_info(py::module_& m) {
    m.attr("MAX_THREADS") = kMaxThreads;
    m.attr("MAX_TRIANGLES") = kMaxTriangles;
    m.def("build_info", []() {
        py::dict d;
        d["version"] = TRBVH_VERSION;
        d["cxx_compiler"] = TRBVH_CXX_COMPILER;
#ifdef _OPENMP
        d["openmp"] = true;
        d["openmp_version"] = _OPENMP;
        d["max_threads"] = omp_get_max_threads();
#else
        d["openmp"] = false;
#endif
#ifdef TRBVH_HAS_CUDA
        d["cuda_compiled"] = true;
        d["cuda_architectures"] = TRBVH_CUDA_ARCHITECTURES;
        d["cuda_compiler_version"] = TRBVH_CUDA_COMPILER_VERSION;
        d["cuda_runtime_version"] = cuda::runtime_version();
#else
        d["cuda_compiled"] = false;
#endif
        return d;
    });
    m.def("cuda_device_count", []() {
#ifdef TRBVH_HAS_CUDA
        return cuda::device_count();
#else
        return 0;
#endif
    });
    m.def("cuda_device_error", []() -> std::string {
#ifdef TRBVH_HAS_CUDA
        return cuda::device_error();
#else
        return "built without CUDA";
#endif
    });
}

}  // namespace trbvh::python
