#include <cmath>
#include <stdexcept>
#include <string>

#include "trbvh/config.hpp"

namespace trbvh {

namespace {

void require(bool ok, const std::string& message) {
    if (!ok) throw std::invalid_argument(message);
}

}  // namespace

void BuildConfig::validate() const {
    require(builder == Builder::Lbvh || builder == Builder::Trbvh || builder == Builder::SweepSah ||
                builder == Builder::Sbvh,
            "builder: not one of the Builder values, got " + std::to_string(static_cast<int>(builder)));
    require(invalid == InvalidTriangles::Raise || invalid == InvalidTriangles::Skip,
            "invalid: not one of the InvalidTriangles values, got " + std::to_string(static_cast<int>(invalid)));
    require(std::isfinite(sah.ci) && sah.ci > 0, "ci must be a positive finite number");
    require(std::isfinite(sah.ct) && sah.ct > 0, "ct must be a positive finite number");
    require(treelet_size >= 3 && treelet_size <= 8,
            "treelet_size must be between 3 and 8, got " + std::to_string(treelet_size));
    require(rounds >= 0, "rounds must be >= 0, got " + std::to_string(rounds));
    require(gamma >= treelet_size, "gamma must be >= treelet_size (" + std::to_string(treelet_size) + "), got " +
                                       std::to_string(gamma));
    require(gamma_growth >= 1, "gamma_growth must be >= 1, got " + std::to_string(gamma_growth));
    require(std::isfinite(split_budget) && split_budget >= 0,
            "split_budget must be a finite number >= 0, got " + std::to_string(split_budget));
    require(split_budget == 0 || builder_presplits(builder),
            std::string("split_budget: builder '") + builder_name(builder) +
                "' takes no pre-split references (lbvh, trbvh and sweep_sah do), so split_budget must be 0, got " +
                std::to_string(split_budget));
    require(std::isfinite(sbvh_alpha) && sbvh_alpha >= 0 && sbvh_alpha <= 1,
            "sbvh_alpha must be in [0, 1], got " + std::to_string(sbvh_alpha));
    require(std::isfinite(sbvh_reference_limit) && sbvh_reference_limit >= 1,
            "sbvh_reference_limit must be a finite number >= 1, got " + std::to_string(sbvh_reference_limit));
    require_thread_count(threads);
}

void require_thread_count(int threads) {
    require(threads >= 0 && threads <= kMaxThreads, "threads must be between 1 and " + std::to_string(kMaxThreads) +
                                                         " (or 0 for all), got " + std::to_string(threads));
}

Builder parse_builder(const std::string& name) {
    if (name == "lbvh") return Builder::Lbvh;
    if (name == "trbvh") return Builder::Trbvh;
    if (name == "sweep_sah") return Builder::SweepSah;
    if (name == "sbvh") return Builder::Sbvh;
    throw std::invalid_argument("builder: unknown builder '" + name + "' (available: lbvh, trbvh, sweep_sah, sbvh)");
}

InvalidTriangles parse_invalid_triangles(const std::string& name) {
    if (name == "raise") return InvalidTriangles::Raise;
    if (name == "skip") return InvalidTriangles::Skip;
    throw std::invalid_argument("invalid: unknown policy '" + name + "' (available: raise, skip)");
}

const char* builder_name(Builder b) {
    switch (b) {
        case Builder::Lbvh: return "lbvh";
        case Builder::Trbvh: return "trbvh";
        case Builder::SweepSah: return "sweep_sah";
        case Builder::Sbvh: return "sbvh";
    }
    return "?";
}

bool builder_presplits(Builder b) {
    switch (b) {
        case Builder::Lbvh: return true;
        case Builder::Trbvh: return true;
        case Builder::SweepSah: return true;
        case Builder::Sbvh: return false;
    }
    return false;
}

}  // namespace trbvh
