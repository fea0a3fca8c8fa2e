// Per-stage GPU times of a build from CUDA events recorded on the backend's stream between stages.
#pragma once

#include <map>
#include <string>
#include <utility>
#include <vector>

#include <cuda_runtime.h>

namespace trbvh::cuda {

class StageEvents {
public:
    StageEvents();
    ~StageEvents();
    StageEvents(const StageEvents&) = delete;
    StageEvents& operator=(const StageEvents&) = delete;

    /// Ends the running stage under `name` and starts the next.
    void lap(const std::string& name);

    /// Waits for the stream and adds each stage's milliseconds to `out`.
    void collect(std::map<std::string, double>& out);

private:
    cudaEvent_t start_;
    std::vector<std::pair<std::string, cudaEvent_t>> laps_;
};

}  // namespace trbvh::cuda
