#include "cpu/lbvh_builder.hpp"

#include "cpu/lbvh_subtrees.hpp"
#include "cpu/morton_codes.hpp"
#include "cpu/radix_sort.hpp"
#include "trbvh/core/morton.hpp"

namespace trbvh::cpu {

namespace {

/// The references' 60-bit Morton codes (§3.1), sorted; `order` gets the reference at each position.
NoInitVector<std::uint64_t> sorted_morton_codes(const References& refs, int threads, NoInitVector<std::int32_t>& order,
                                                StageTimer& timer) {
    NoInitVector<std::uint64_t> codes = morton_codes(refs, morton_grid_bounds(refs, threads), order, threads);
    timer.lap("morton");
    radix_sort_pairs(codes, order, kMortonBits, threads);
    timer.lap("sort");
    return codes;
}

}  // namespace

void build_lbvh_tree(const References& refs, const BuildConfig& config, int threads, BinaryTree& tree,
                     StageTimer& timer) {
    NoInitVector<std::int32_t> order;
    const NoInitVector<std::uint64_t> codes = sorted_morton_codes(refs, threads, order, timer);
    lbvh_tree(codes, order, refs, config.sah, tree, threads, timer);
}

void build_lbvh(const References& refs, const BuildConfig& config, int threads, Bvh& out, StageTimer& timer) {
    NoInitVector<std::int32_t> order;
    const NoInitVector<std::uint64_t> codes = sorted_morton_codes(refs, threads, order, timer);
    lbvh_subtrees(codes, order, refs, config.sah, out, threads, timer);
}

}  // namespace trbvh::cpu
