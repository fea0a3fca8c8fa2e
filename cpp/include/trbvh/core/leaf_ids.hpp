// A final leaf's triangle ids (§3.1): sorted, with the references of one triangle that fall into the leaf
// merged into one (only pre-splitting makes them). Written once for the CPU's collapse and the GPU's.
#pragma once

#include <cstdint>

#include "trbvh/core/hd.hpp"

namespace trbvh {

/// Sorts ids[0, n) by insertion: a leaf holds a few references.
TRBVH_HD void insertion_sort(std::int32_t* ids, std::int32_t n) {
    for (std::int32_t i = 1; i < n; ++i) {
        const std::int32_t v = ids[i];
        std::int32_t j = i;
        for (; j > 0 && ids[j - 1] > v; --j) ids[j] = ids[j - 1];
        ids[j] = v;
    }
}

/// Writes the sorted ids[0, n) to out with repeats merged (out may be ids itself); returns how many remain.
TRBVH_HD std::int32_t copy_unique(const std::int32_t* ids, std::int32_t n, std::int32_t* out) {
    std::int32_t kept = 0;
    for (std::int32_t j = 0; j < n; ++j)
        if (j == 0 || ids[j] != ids[j - 1]) out[kept++] = ids[j];
    return kept;
}

}  // namespace trbvh
