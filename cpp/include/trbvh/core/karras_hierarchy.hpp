// The LBVH hierarchy of Karras 2012 ("Maximizing parallelism in the construction of BVHs, octrees and
// k-d trees"), §4: every internal node is found independently from the sorted keys, so all of them are
// built in parallel. Node numbering: internal node i in [0, m-1), leaf k at m-1+k; the root is node 0.
#pragma once

#include <cstdint>

#include "trbvh/core/hd.hpp"

namespace trbvh {

/// δ(i, j): the length of the longest common prefix of keys i and j, with the index appended to break
/// ties between equal keys (Karras 2012 §4, "duplicate keys"); -1 outside [0, m).
TRBVH_HD int karras_delta(const std::uint64_t* keys, std::int64_t m, std::int64_t i, std::int64_t j) {
    if (j < 0 || j >= m) return -1;
    std::uint64_t x = keys[i] ^ keys[j];
    if (x != 0) return clz64(x);
    return 64 + clz32(static_cast<std::uint32_t>(i) ^ static_cast<std::uint32_t>(j));
}

struct KarrasNode {
    int left;   ///< node id of the left child
    int right;  ///< node id of the right child
};

/// Children of internal node i (Karras 2012, Fig. 4): the direction of its range, the range's other end
/// by exponential then binary search, and the split position by binary search on δ.
TRBVH_HD KarrasNode karras_internal_node(const std::uint64_t* keys, std::int64_t m, std::int64_t i) {
    int d = (karras_delta(keys, m, i, i + 1) - karras_delta(keys, m, i, i - 1)) >= 0 ? 1 : -1;
    int delta_min = karras_delta(keys, m, i, i - d);
    std::int64_t lmax = 2;
    while (karras_delta(keys, m, i, i + lmax * d) > delta_min) lmax *= 2;
    std::int64_t l = 0;
    for (std::int64_t t = lmax / 2; t >= 1; t /= 2)
        if (karras_delta(keys, m, i, i + (l + t) * d) > delta_min) l += t;
    std::int64_t j = i + l * d;
    int delta_node = karras_delta(keys, m, i, j);
    std::int64_t s = 0;
    for (std::int64_t t = (l + 1) / 2;; t = (t + 1) / 2) {
        if (karras_delta(keys, m, i, i + (s + t) * d) > delta_node) s += t;
        if (t == 1) break;
    }
    std::int64_t split = i + s * d + (d < 0 ? -1 : 0);
    std::int64_t first = i < j ? i : j;
    std::int64_t last = i < j ? j : i;
    std::int64_t leaf_base = m - 1;
    KarrasNode node;
    node.left = static_cast<int>(first == split ? leaf_base + split : split);
    node.right = static_cast<int>(last == split + 1 ? leaf_base + split + 1 : split + 1);
    return node;
}

}  // namespace trbvh
