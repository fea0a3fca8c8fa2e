#include "cpu/treelet_optimization.hpp"

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <memory>
#include <vector>

#include "cpu/bottom_up_fit.hpp"
#include "cpu/parallel.hpp"
#include "cpu/treelet_batch_dp.hpp"
#include "trbvh/core/treelet.hpp"

namespace trbvh::cpu {

namespace {

TreeArrays tree_arrays(BinaryTree& tree) {
    return {tree.left.data(), tree.right.data(), tree.parent.data(), tree.box.data(), tree.area.data(),
            tree.count.data(), tree.cost.data(), tree.num_internal()};
}

/// One thread's treelet machinery, allocated once per round.
struct TreeletWorker {
    TreeArrays tree;
    std::int32_t* final_size;
    int n;
    SahParams sah;
    TreeletForm form;
    const SubsetSchedule* schedule;
    TreeletScratch scratch{};
    TreeletBatch batch{};
    TreeletFormation formation[kTreeletBatch];
    Aabb leaf_box[kTreeletBatch][kMaxTreeletLeaves];

    /// Restructures the treelets under `roots` (pairwise disjoint, children done), after refreshing each
    /// root's C(n) from its children.
    void restructure(const std::int32_t* roots, int k) {
        for (int j = 0; j < k; ++j) {
            const std::int32_t v = roots[j];
            tree.cost[v] = subtree_cost(sah, tree.area[v], tree.count[v], tree.cost[tree.left[v]],
                                        tree.cost[tree.right[v]]);
        }
        if (form == TreeletForm::OneThread) {
            for (int j = 0; j < k; ++j) restructure_treelet(tree, roots[j], n, sah, scratch);
        } else if (form == TreeletForm::EmulatedWarp) {
            EmulatedWarp warp;
            for (int j = 0; j < k; ++j) restructure_treelet(warp, tree, roots[j], n, *schedule, sah, scratch);
        } else {
            restructure_batch(roots, k);
        }
    }

    /// Final sizes (BinaryTree::final_size) of a treelet's internal nodes, children before parents: the
    /// nodes were formed, and are rewritten, with every internal node in a later slot than its parent.
    void refit_final_sizes(const TreeletNodes& nodes) {
        for (int j = n - 2; j >= 0; --j) {
            const std::int32_t v = nodes.internal[j];
            const std::int32_t l = tree.left[v], r = tree.right[v];
            const bool as_leaf = prefers_leaf(sah, tree.area[v], tree.count[v], tree.cost[l], tree.cost[r]);
            final_size[v] = as_leaf ? 1 : 1 + final_size[l] + final_size[r];
        }
    }

    /// Formation runs step by step across the batch, so that the memory reads of different treelets,
    /// which do not depend on each other, overlap.
    void restructure_batch(const std::int32_t* roots, int k) {
        for (int lane = 0; lane < k; ++lane) begin_treelet(tree, roots[lane], formation[lane]);
        for (int leaves = 2; leaves < n; ++leaves)
            for (int lane = 0; lane < k; ++lane) grow_treelet(tree, formation[lane]);
        for (int lane = 0; lane < k; ++lane) {
            for (int i = 0; i < n; ++i) {
                const std::int32_t leaf = formation[lane].nodes.leaf[i];
                leaf_box[lane][i] = tree.box[leaf];
                batch.set_leaf(lane, i, tree.box[leaf], tree.cost[leaf], tree.count[leaf]);
            }
        }
        optimize_treelet_batch(batch, n, sah);
        const std::uint32_t full = (1u << n) - 1u;
        for (int lane = 0; lane < k; ++lane) {
            if (batch.cost[full][lane] < tree.cost[roots[lane]]) {  // §4.5: no write-back without improvement
                const TreeletBatchLane dp{batch, lane, sah};
                TreeletTopology topology;
                reconstruct_treelet(dp, formation[lane].nodes, n, topology);
                write_treelet(tree, formation[lane].nodes, leaf_box[lane], topology, dp, n);
            }
            refit_final_sizes(formation[lane].nodes);
        }
    }
};

}  // namespace

void optimize_treelets(BinaryTree& tree, const BuildConfig& config, int threads, TreeletForm form) {
    const std::int32_t m = tree.num_leaves;
    if (m < 2) return;
    tree.range_numbered = false;
    const TreeArrays nodes = tree_arrays(tree);
    SubsetSchedule schedule;
    make_subset_schedule(config.treelet_size, kWarpWidth, schedule);
    // arrivals[v]: how many children of treelet root v are done (below γ counts as done from the start).
    std::unique_ptr<std::atomic<std::uint8_t>[]> arrivals(new std::atomic<std::uint8_t>[m - 1]);
    std::vector<std::uint8_t> starts(static_cast<std::size_t>(m - 1));
    constexpr std::int32_t kChunk = 8192;
    std::int64_t gamma = config.gamma;
    for (int round = 0; round < config.rounds; ++round) {
        // γ only grows, so once the root is too small no later round has a treelet either.
        if (nodes.count[0] < gamma) break;
        const std::int32_t min_count = static_cast<std::int32_t>(gamma);
#pragma omp parallel num_threads(threads)
        {
            auto worker = std::make_unique<TreeletWorker>();
            worker->tree = nodes;
            worker->final_size = tree.final_size.data();
            worker->n = config.treelet_size;
            worker->sah = config.sah;
            worker->form = form;
            worker->schedule = &schedule;
#pragma omp for schedule(static)
            for (std::int32_t v = 0; v < m - 1; ++v) {
                starts[v] = 0;
                if (nodes.count[v] < min_count) continue;
                const int done = (nodes.count[nodes.left[v]] < min_count) + (nodes.count[nodes.right[v]] < min_count);
                arrivals[v].store(static_cast<std::uint8_t>(done), std::memory_order_relaxed);
                starts[v] = done == 2;
            }
            // (the loop's implicit barrier: every counter is set before any walk starts)
            std::vector<std::int32_t> ready;
            // Restructures the last (up to kTreeletBatch) ready roots; the second child to finish hands its parent on.
            auto restructure_ready = [&]() {
                const int k = static_cast<int>(std::min<std::size_t>(ready.size(), kTreeletBatch));
                std::int32_t roots[kTreeletBatch];
                std::copy(ready.end() - k, ready.end(), roots);
                ready.resize(ready.size() - static_cast<std::size_t>(k));
                worker->restructure(roots, k);
                for (int j = 0; j < k; ++j) {
                    const std::int32_t parent = nodes.parent[roots[j]];
                    if (parent >= 0 && arrivals[parent].fetch_add(1, std::memory_order_acq_rel) == 1)
                        ready.push_back(parent);
                }
            };
            // Walks start chunk by chunk, handed out dynamically for balance; batches are kept full until
            // the last chunk is taken, then each thread finishes the walks it holds.
#pragma omp for schedule(dynamic, 1)
            for (std::int32_t chunk = 0; chunk < (m - 1 + kChunk - 1) / kChunk; ++chunk) {
                const std::int32_t end = std::min(m - 1, (chunk + 1) * kChunk);
                for (std::int32_t v = chunk * kChunk; v < end; ++v)
                    if (starts[v]) ready.push_back(v);
                while (ready.size() >= static_cast<std::size_t>(kTreeletBatch)) restructure_ready();
            }
            while (!ready.empty()) restructure_ready();
        }
        gamma = std::min<std::int64_t>(gamma * config.gamma_growth, INT32_MAX);
    }
    // The batched form keeps the final sizes as it goes; the other two rewrite treelets inside core code that
    // does not report which nodes it relinked, so their final sizes are refitted over the whole tree.
    if (form != TreeletForm::Batched) refit_final_sizes(tree, config.sah, threads);
}

}  // namespace trbvh::cpu
