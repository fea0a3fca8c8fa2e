#include "cpu/treelet_optimization.hpp"

#include <algorithm>
#include <cstdint>
#include <vector>

#include "cpu/bottom_up_traversal.hpp"
#include "cpu/parallel.hpp"
#include "trbvh/core/treelet.hpp"

namespace trbvh::cpu {

namespace {

TreeArrays tree_arrays(BinaryTree& tree) {
    return {tree.left.data(), tree.right.data(), tree.parent.data(), tree.box.data(), tree.area.data(),
            tree.count.data(), tree.cost.data(), tree.num_internal()};
}

int thread_index() {
#ifdef _OPENMP
    return omp_get_thread_num();
#else
    return 0;
#endif
}

}  // namespace

void optimize_treelets(BinaryTree& tree, const BuildConfig& config, int threads, TreeletForm form) {
    const int n = config.treelet_size;
    const SahParams sah = config.sah;
    const TreeArrays nodes = tree_arrays(tree);
    SubsetSchedule schedule;
    make_subset_schedule(n, kWarpWidth, schedule);
    std::vector<TreeletScratch> scratch(static_cast<std::size_t>(threads));
    std::int64_t gamma = config.gamma;
    for (int round = 0; round < config.rounds; ++round) {
        // γ only grows, so once the root is too small no later round has a treelet either.
        if (tree.num_leaves == 0 || tree.count[0] < gamma) break;
        const std::int32_t min_count = static_cast<std::int32_t>(gamma);
        bottom_up_traversal(
            tree, threads, [](std::int32_t, std::int32_t) {},
            [&](std::int32_t node) {
                const std::int32_t l = nodes.left[node], r = nodes.right[node];
                nodes.cost[node] = subtree_cost(sah, nodes.area[node], nodes.count[node], nodes.cost[l], nodes.cost[r]);
                if (nodes.count[node] < min_count) return;
                TreeletScratch& sc = scratch[static_cast<std::size_t>(thread_index())];
                if (form == TreeletForm::OneThread) {
                    restructure_treelet(nodes, node, n, sah, sc);
                } else {
                    EmulatedWarp warp;
                    restructure_treelet(warp, nodes, node, n, schedule, sah, sc);
                }
            });
        gamma = std::min<std::int64_t>(gamma * config.gamma_growth, INT32_MAX);
    }
}

}  // namespace trbvh::cpu
