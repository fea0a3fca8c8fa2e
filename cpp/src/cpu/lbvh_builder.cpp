#include "cpu/lbvh_builder.hpp"

#include "cpu/bottom_up_fit.hpp"
#include "cpu/lbvh_hierarchy.hpp"
#include "cpu/morton_codes.hpp"
#include "cpu/radix_sort.hpp"
#include "trbvh/core/morton.hpp"

namespace trbvh::cpu {

void build_lbvh_tree(const References& refs, const BuildConfig& config, int threads, BinaryTree& tree,
                     StageTimer& timer) {
    std::vector<std::uint64_t> codes = morton_codes(refs, morton_grid_bounds(refs, threads), threads);
    std::vector<std::int32_t> order(refs.size());
    for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<std::int32_t>(i);
    timer.lap("morton");
    radix_sort_pairs(codes, order, kMortonBits, threads);
    timer.lap("sort");
    lbvh_hierarchy(codes, order, tree, threads);
    timer.lap("hierarchy");
    bottom_up_fit(tree, refs, config.sah, threads);
    timer.lap("fit");
}

}  // namespace trbvh::cpu
