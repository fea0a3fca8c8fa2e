// The LBVH hierarchy of Karras 2012 ("Maximizing parallelism in the construction of BVHs, octrees and
// k-d trees"), §4: every internal node is found independently from the sorted keys, so all of them are
// built in parallel. Node numbering: internal node i in [0, m-1), leaf k at m-1+k; the root is node 0.
#pragma once

#include <cstdint>

#include "trbvh/core/hd.hpp"

namespace trbvh {

struct KarrasNode {
    int left;   ///< node id of the left child
    int right;  ///< node id of the right child
    int count;  ///< the keys of its range, last − first + 1: N(n) of its subtree
};

/// The most keys the functions below take: every index they form, i + 2^k·d with 2^k <= 2^30, fits an int32.
constexpr std::int64_t kMaxKarrasKeys = std::int64_t{1} << 30;

/// δ(i, j): the length of the longest common prefix of keys i and j, with the index appended to break
/// ties between equal keys (Karras 2012 §4, "duplicate keys"); -1 outside [0, m). Key i comes loaded, and
/// j is range-checked by one unsigned compare.
TRBVH_HD int karras_delta(const std::uint64_t* keys, std::int32_t m, std::uint64_t key_i, std::int32_t i,
                          std::int32_t j) {
    if (static_cast<std::uint32_t>(j) >= static_cast<std::uint32_t>(m)) return -1;
    const std::uint64_t x = key_i ^ keys[j];
    return x != 0 ? clz64(x) : 64 + clz32(static_cast<std::uint32_t>(i) ^ static_cast<std::uint32_t>(j));
}

/// Children of internal node i of m <= kMaxKarrasKeys keys (Karras 2012, Fig. 4): the direction of its
/// range, the range's other end by exponential then binary search, and the split position by binary search
/// on δ. The searches stop at the first step outside [0, m), at most 2^30 away, so 32-bit indices suffice
/// (on a GPU, 64-bit integer arithmetic takes two instructions per operation). The binary searches add their
/// steps by selects, not branches, which they would mispredict half the time.
TRBVH_HD KarrasNode karras_internal_node(const std::uint64_t* keys, std::int32_t m, std::int32_t i) {
    const std::uint64_t key_i = keys[i];
    const int delta_next = karras_delta(keys, m, key_i, i, i + 1);
    const int delta_prev = karras_delta(keys, m, key_i, i, i - 1);
    const std::int32_t d = delta_next - delta_prev >= 0 ? 1 : -1;
    const int delta_min = d > 0 ? delta_prev : delta_next;
    std::int32_t lmax = 2;
    while (karras_delta(keys, m, key_i, i, i + lmax * d) > delta_min) lmax *= 2;
    std::int32_t l = 0;
    for (std::int32_t t = lmax / 2; t >= 1; t /= 2)
        l += karras_delta(keys, m, key_i, i, i + (l + t) * d) > delta_min ? t : 0;
    const std::int32_t j = i + l * d;
    const int delta_node = karras_delta(keys, m, key_i, i, j);
    std::int32_t s = 0;
    for (std::int32_t t = (l + 1) / 2;; t = (t + 1) / 2) {
        s += karras_delta(keys, m, key_i, i, i + (s + t) * d) > delta_node ? t : 0;
        if (t == 1) break;
    }
    const std::int32_t split = i + s * d + (d < 0 ? -1 : 0);
    const std::int32_t first = i < j ? i : j;
    const std::int32_t last = i < j ? j : i;
    const std::int32_t leaf_base = m - 1;
    KarrasNode node;
    node.left = first == split ? leaf_base + split : split;
    node.right = last == split + 1 ? leaf_base + split + 1 : split + 1;
    node.count = last - first + 1;
    return node;
}

}  // namespace trbvh
