#include "cpu/lbvh_builder.hpp"

#include "cpu/bottom_up_fit.hpp"
#include "cpu/lbvh_hierarchy.hpp"
#include "cpu/morton_codes.hpp"
#include "cpu/radix_sort.hpp"
#include "trbvh/core/morton.hpp"

namespace trbvh::cpu {

void build_lbvh_tree(const References& refs, const BuildConfig& config, int threads, BinaryTree& tree,
                     StageTimer& timer) {
    NoInitVector<std::int32_t> order;
    NoInitVector<std::uint64_t> codes = morton_codes(refs, morton_grid_bounds(refs, threads), order, threads);
    timer.lap("morton");
    radix_sort_pairs(codes, order, kMortonBits, threads);
    timer.lap("sort");
    lbvh_hierarchy(codes, order, tree, threads);
    timer.lap("hierarchy");
    bottom_up_fit(tree, refs, config.sah, threads);
    timer.lap("fit");
}

}  // namespace trbvh::cpu
