#include "cuda_check.hpp"
#include "stage_events.hpp"
#include "stream.hpp"

namespace trbvh::cuda {

StageEvents::StageEvents() {
    check(cudaEventCreate(&start_), "cudaEventCreate");
    check(cudaEventRecord(start_, backend_stream()), "cudaEventRecord");
}

StageEvents::~StageEvents() {
    cudaEventDestroy(start_);
    for (auto& lap : laps_) cudaEventDestroy(lap.second);
}

void StageEvents::lap(const std::string& name) {
    cudaEvent_t e;
    check(cudaEventCreate(&e), "cudaEventCreate");
    laps_.emplace_back(name, e);
    check(cudaEventRecord(e, backend_stream()), "cudaEventRecord");
}

void StageEvents::collect(std::map<std::string, double>& out) {
    synchronize("timing the build's stages");
    cudaEvent_t previous = start_;
    for (auto& lap : laps_) {
        float ms = 0.0f;
        check(cudaEventElapsedTime(&ms, previous, lap.second), "cudaEventElapsedTime");
        out[lap.first] += ms;
        previous = lap.second;
    }
}

}  // namespace trbvh::cuda
