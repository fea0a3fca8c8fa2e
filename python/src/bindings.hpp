// Each bind_*.cpp registers one part of the library on the extension module.
#pragma once

#include <pybind11/pybind11.h>

namespace trbvh::python {

void bind_build(pybind11::module_& m);
void bind_core_math(pybind11::module_& m);
void bind_build_info(pybind11::module_& m);
void bind_cuda(pybind11::module_& m);
void bind_host_memory(pybind11::module_& m);
void bind_presplit(pybind11::module_& m);
void bind_trace(pybind11::module_& m);
void bind_treelet(pybind11::module_& m);

}  // namespace trbvh::python
