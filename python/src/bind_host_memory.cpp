// trbvh._core.host_memory(), set_host_cache_limit() and release_host_memory(): the large blocks that builds
// keep mapped for the next build (trbvh/no_init_vector.hpp).
#include "bindings.hpp"
#include "trbvh/no_init_vector.hpp"

namespace py = pybind11;

namespace trbvh::python {

void bind_host_memory(py::module_& m) {
    m.def("host_memory", []() {
        py::dict d;
        d["cached_bytes"] = cached_block_bytes();
        d["cache_limit_bytes"] = block_cache_limit();
        return d;
    });
    m.def("set_host_cache_limit", &set_block_cache_limit, py::arg("bytes"),
          "The most bytes of released large blocks kept mapped for later builds; 0 keeps none.");
    m.def("release_host_memory", &release_cached_blocks,
          "Returns the blocks kept for later builds to the system; the limit stays.");
}

}  // namespace trbvh::python
