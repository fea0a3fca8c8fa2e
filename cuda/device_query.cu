// Whether a CUDA device is usable, without failing when the driver or the card is absent.
#include <cuda_runtime.h>

#include "device_query.hpp"

namespace trbvh::cuda {

int device_count() {
    int count = 0;
    if (cudaGetDeviceCount(&count) != cudaSuccess) {
        cudaGetLastError();  // clear the sticky error so later calls start clean
        return 0;
    }
    return count;
}

int runtime_version() {
    int v = 0;
    cudaRuntimeGetVersion(&v);
    return v;
}

}  // namespace trbvh::cuda
