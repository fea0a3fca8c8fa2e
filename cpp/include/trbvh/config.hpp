// Build configuration: one plain struct with the paper's defaults (§6: n = 7, γ = 7, 3 rounds, γ doubled).
#pragma once

#include <string>

#include "trbvh/core/sah.hpp"

namespace trbvh {

/// The algorithm that makes the hierarchy; every one ends in the same Eq. 2 leaf collapse.
enum class Builder {
    Lbvh,  ///< Karras 2012 hierarchy + Eq. 2 leaf collapse
    Trbvh,  ///< LBVH + treelet restructuring (§4) + Eq. 2 leaf collapse: the paper's method
    SweepSah,  ///< full-sweep SAH of MacDonald & Booth 1990 + Eq. 2 leaf collapse (the paper's baseline)
    Sbvh,      ///< spatial splits of Stich et al. 2009 + Eq. 2 leaf collapse (the paper's baseline with splits)
};

/// What build() does with a triangle that has an index out of range or a non-finite corner.
enum class InvalidTriangles {
    Raise,  ///< throw std::invalid_argument naming the first bad row
    Skip,   ///< build over the valid triangles only (trbvh/valid_triangles.hpp); prim ids stay the input's
};

/// The most CPU threads a build or a ray query runs on. More is refused: OpenMP would try to start them all,
/// and the process can die of it.
constexpr int kMaxThreads = 1024;

/// Throws std::invalid_argument unless 0 <= threads <= kMaxThreads (0: all available), naming `threads`.
void require_thread_count(int threads);

/// Everything a build() takes besides the mesh; the defaults are the paper's (§6).
struct BuildConfig {
    Builder builder = Builder::Trbvh;  ///< the paper's method, the default of Python's trbvh.build() too
    InvalidTriangles invalid = InvalidTriangles::Raise;  ///< what an index out of range or a non-finite corner does
    SahParams sah{};          ///< Ci = 1.2, Ct = 1 of Eq. 1 and 2 (the leaf collapse and treelet DP's costs)
    int treelet_size = 7;     ///< n, leaves per treelet (§4), 3..8
    int rounds = 3;           ///< optimization rounds (§4.6)
    int gamma = 7;            ///< minimum subtree size of a treelet root in the first round (§4.6)
    int gamma_growth = 2;     ///< γ is multiplied by this after each round (§4.6)
    float split_budget = 0;   ///< β of §5: at most floor(β·m) extra references
    float sbvh_alpha = 1e-5f; ///< SBVH's overlap threshold α
    float sbvh_reference_limit = 2; ///< SBVH: at most this many references per triangle, on average
    int threads = 0;          ///< CPU threads, at most kMaxThreads; 0 = all available

    /// Throws std::invalid_argument on a parameter out of range.
    void validate() const;
};

/// The builder of a name: "lbvh", "trbvh", "sweep_sah" or "sbvh"; throws std::invalid_argument on any other.
Builder parse_builder(const std::string& name);
/// The name parse_builder() takes for `b`; "?" for a value outside the enum.
const char* builder_name(Builder b);

/// "raise" or "skip"; throws std::invalid_argument on any other name.
InvalidTriangles parse_invalid_triangles(const std::string& name);

/// Whether a builder takes pre-split references (§5, split_budget > 0). The pre-split is a pass of its own,
/// which §5 notes any builder can follow: the LBVH-based builders, whose spatial-median planes it cuts at
/// (§5.2), and SweepSAH, which shows how far the same references go under a full top-down SAH sweep. SBVH
/// splits references itself (sbvh_alpha), so for it split_budget must stay 0.
bool builder_presplits(Builder b);

}  // namespace trbvh
