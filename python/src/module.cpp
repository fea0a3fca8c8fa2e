// The extension module trbvh._core: the C++ library behind the Python API in python/trbvh.
#include "bindings.hpp"

PYBIND11_MODULE(_core, m) {
    m.doc() = "trbvh native core (C++/OpenMP, optional CUDA)";
    trbvh::python::bind_build(m);
    trbvh::python::bind_core_math(m);
    trbvh::python::bind_build_info(m);
    trbvh::python::bind_cuda(m);
    trbvh::python::bind_host_memory(m);
    trbvh::python::bind_presplit(m);
    trbvh::python::bind_trace(m);
    trbvh::python::bind_treelet(m);
}
