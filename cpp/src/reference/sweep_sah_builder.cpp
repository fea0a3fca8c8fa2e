#include "reference/sweep_sah_builder.hpp"

#include "cpu/bottom_up_fit.hpp"
#include "reference/object_split_sweep.hpp"
#include "reference/range_node_ids.hpp"

namespace trbvh::cpu {

namespace {

/// Subtrees with at least this many references are handed to another task.
constexpr std::int32_t kTaskGrain = 4096;

/// The build state shared by all tasks. A node owns the range [begin, end) of each order and of both
/// scratch arrays, so concurrent nodes never touch the same element.
struct SweepState {
    SweepOrders orders;
    std::vector<SweepItem> scratch_items;
    std::vector<float> scratch_areas;
    BinaryTree* tree;
};

struct Range {
    std::int32_t begin, end, node;
};

void build_subtree(SweepState& s, Range root) {
    BinaryTree& tree = *s.tree;
    std::vector<Range> pending{root};
    while (!pending.empty()) {
        const Range r = pending.back();
        pending.pop_back();
        const std::int32_t n = r.end - r.begin;
        const std::array<const SweepItem*, 3> orders{&s.orders[0][r.begin], &s.orders[1][r.begin],
                                                     &s.orders[2][r.begin]};
        const ObjectSplit split = find_object_split(orders, n, &s.scratch_areas[r.begin]);

        // The split axis's order is partitioned already; the other two follow it stably.
        const SweepItem pivot = s.orders[split.axis][r.begin + split.position];
        for (int axis = 0; axis < 3; ++axis)
            if (axis != split.axis)
                partition_stable(&s.orders[axis][r.begin], n, split.axis, pivot, &s.scratch_items[r.begin]);

        const std::int32_t mid = r.begin + split.position;
        std::int32_t left, right;
        link_children(tree, r.node, r.begin, mid, r.end, left, right);
        for (const Range child : {Range{r.begin, mid, left}, Range{mid, r.end, right}}) {
            const std::int32_t size = child.end - child.begin;
            if (size == 1) {
                tree.leaf_ref[child.begin] = s.orders[0][child.begin].id;
            } else if (size >= kTaskGrain) {
#pragma omp task default(none) firstprivate(child) shared(s)
                build_subtree(s, child);
            } else {
                pending.push_back(child);
            }
        }
    }
}

}  // namespace

void build_sweep_sah_tree(const References& refs, const BuildConfig& config, int threads, BinaryTree& tree,
                          StageTimer& timer) {
    const std::int32_t m = static_cast<std::int32_t>(refs.size());
    tree.resize(m);
    if (m == 0) return;

    std::vector<SweepItem> items(refs.size());
    for (std::int32_t i = 0; i < m; ++i) items[i] = {refs.box[i], i};
    SweepState state{sorted_by_centroid(items, threads), std::vector<SweepItem>(refs.size()),
                     std::vector<float>(refs.size()), &tree};
    timer.lap("sort");

    if (m == 1) {
        tree.leaf_ref[0] = 0;
    } else {
#pragma omp parallel num_threads(threads)
#pragma omp single
        build_subtree(state, Range{0, m, 0});
    }
    timer.lap("sweep");
    tree.range_numbered = true;  // link_children numbers by leaf ranges
    bottom_up_fit(tree, refs, config.sah, threads);
    timer.lap("fit");
}

}  // namespace trbvh::cpu
