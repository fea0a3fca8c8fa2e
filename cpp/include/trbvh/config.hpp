// Build configuration: one plain struct with the paper's defaults (§6: n = 7, γ = 7, 3 rounds, γ doubled).
#pragma once

#include <string>

#include "trbvh/core/sah.hpp"

namespace trbvh {

enum class Builder {
    Lbvh,  ///< Karras 2012 hierarchy + Eq. 2 leaf collapse
    Trbvh,  ///< LBVH + treelet restructuring (§4) + Eq. 2 leaf collapse: the paper's method
    SweepSah,  ///< full-sweep SAH of MacDonald & Booth 1990 + Eq. 2 leaf collapse (the paper's baseline)
    Sbvh,      ///< spatial splits of Stich et al. 2009 + Eq. 2 leaf collapse (the paper's baseline with splits)
};

struct BuildConfig {
    Builder builder = Builder::Lbvh;
    SahParams sah{};
    int treelet_size = 7;     ///< n, leaves per treelet (§4), 3..8
    int rounds = 3;           ///< optimization rounds (§4.6)
    int gamma = 7;            ///< minimum subtree size of a treelet root in the first round (§4.6)
    int gamma_growth = 2;     ///< γ is multiplied by this after each round (§4.6)
    float split_budget = 0;   ///< β of §5: at most floor(β·m) extra references
    float sbvh_alpha = 1e-5f; ///< SBVH's overlap threshold α
    float sbvh_reference_limit = 2; ///< SBVH: at most this many references per triangle, on average
    int threads = 0;          ///< CPU threads; 0 = all available

    /// Throws std::invalid_argument on a parameter out of range.
    void validate() const;
};

Builder parse_builder(const std::string& name);
const char* builder_name(Builder b);

/// Whether a builder takes pre-split references (§5, split_budget > 0): those that start from the LBVH,
/// whose spatial-median planes the pre-split cuts at (§5.2). SweepSAH, the unsplit baseline, partitions
/// by SAH instead, and SBVH splits references itself (sbvh_alpha); for them split_budget must stay 0.
bool builder_presplits(Builder b);

}  // namespace trbvh
