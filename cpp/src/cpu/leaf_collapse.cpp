#include "cpu/leaf_collapse.hpp"

#include <algorithm>

#include "cpu/bottom_up_traversal.hpp"

namespace trbvh::cpu {

namespace {

/// Appends the triangle ids of the references under `node`, left to right, to `out` and returns how
/// many were appended after removing repeats of one triangle.
std::int32_t gather_leaf(const BinaryTree& tree, const References& refs, std::int32_t node, std::int32_t* out,
                         std::vector<std::int32_t>& stack) {
    std::int32_t n = 0;
    stack.assign(1, node);
    while (!stack.empty()) {
        std::int32_t v = stack.back();
        stack.pop_back();
        if (tree.is_leaf(v)) {
            out[n++] = refs.prim[tree.leaf_ref[v - tree.num_internal()]];
        } else {
            stack.push_back(tree.right[v]);
            stack.push_back(tree.left[v]);
        }
    }
    std::sort(out, out + n);
    return static_cast<std::int32_t>(std::unique(out, out + n) - out);
}

}  // namespace

void leaf_collapse(const BinaryTree& tree, const References& refs, const SahParams& sah, Bvh& out, int threads) {
    out.box.clear();
    out.left.clear();
    out.right.clear();
    out.prim_start.clear();
    out.prim_count.clear();
    out.prim_ids.clear();
    const std::int32_t m = tree.num_leaves;
    if (m == 0) return;

    // Final subtree sizes, bottom-up: a node where Eq. 2 picks the leaf case becomes one final node.
    std::vector<std::uint8_t> collapse(static_cast<std::size_t>(tree.num_nodes()), 1);
    std::vector<std::int32_t> final_size(static_cast<std::size_t>(tree.num_nodes()), 1);
    bottom_up_traversal(
        tree, threads, [](std::int32_t, std::int32_t) {},
        [&](std::int32_t node) {
            const std::int32_t l = tree.left[node], r = tree.right[node];
            collapse[node] = prefers_leaf(sah, tree.area[node], tree.count[node], tree.cost[l], tree.cost[r]);
            final_size[node] = collapse[node] ? 1 : 1 + final_size[l] + final_size[r];
        });

    // Pre-order numbering, top-down: a left child follows its parent, a right child follows the left
    // child's subtree; reference ranges follow the same left-to-right order.
    const std::int32_t num_final = final_size[0];
    out.box.resize(num_final);
    out.left.assign(num_final, -1);
    out.right.assign(num_final, -1);
    out.prim_start.resize(num_final);
    out.prim_count.assign(num_final, 0);
    std::vector<std::int32_t> source(num_final);
    std::vector<std::int32_t> leaves;
    struct Item {
        std::int32_t node, index, ref_offset;
    };
    std::vector<Item> stack{{0, 0, 0}};
    while (!stack.empty()) {
        Item it = stack.back();
        stack.pop_back();
        source[it.index] = it.node;
        out.box[it.index] = tree.box[it.node];
        out.prim_start[it.index] = it.ref_offset;
        if (collapse[it.node]) {
            leaves.push_back(it.index);
            continue;
        }
        const std::int32_t l = tree.left[it.node], r = tree.right[it.node];
        const std::int32_t li = it.index + 1, ri = it.index + 1 + final_size[l];
        out.left[it.index] = li;
        out.right[it.index] = ri;
        stack.push_back({r, ri, it.ref_offset + tree.count[l]});
        stack.push_back({l, li, it.ref_offset});
    }

    // Gather each leaf's references into its range; leaves are independent.
    std::vector<std::int32_t> gathered(static_cast<std::size_t>(tree.count[0]));
    const std::int64_t num_leaves = static_cast<std::int64_t>(leaves.size());
#pragma omp parallel num_threads(threads)
    {
        std::vector<std::int32_t> walk;
#pragma omp for schedule(dynamic, 256)
        for (std::int64_t i = 0; i < num_leaves; ++i) {
            const std::int32_t index = leaves[i];
            out.prim_count[index] =
                gather_leaf(tree, refs, source[index], &gathered[out.prim_start[index]], walk);
        }
    }

    // Compact away the slots that merged repeats left empty (none without splitting).
    std::vector<std::int32_t> shift(static_cast<std::size_t>(num_final) + 1, 0);
    bool any_repeat = false;
    for (std::int32_t i = 0; i < num_final; ++i) {
        const std::int32_t slots = collapse[source[i]] ? tree.count[source[i]] : 0;
        shift[i + 1] = shift[i] + (slots - out.prim_count[i]);
        any_repeat |= slots != out.prim_count[i];
    }
    if (!any_repeat) {
        out.prim_ids = std::move(gathered);
        return;
    }
    out.prim_ids.resize(gathered.size() - static_cast<std::size_t>(shift[num_final]));
    for (std::int32_t i = 0; i < num_final; ++i) {
        const std::int32_t old_start = out.prim_start[i];
        out.prim_start[i] = old_start - shift[i];
        if (collapse[source[i]])
            std::copy(gathered.begin() + old_start, gathered.begin() + old_start + out.prim_count[i],
                      out.prim_ids.begin() + out.prim_start[i]);
    }
}

}  // namespace trbvh::cpu
