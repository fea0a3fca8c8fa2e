#include "cpu/leaf_collapse.hpp"

#include <algorithm>
#include <atomic>
#include <vector>

#include "cpu/chunked_prefix_sum.hpp"
#include "trbvh/no_init_vector.hpp"

namespace trbvh::cpu {

namespace {

/// Subtrees of at least this many final nodes are emitted by a task of their own.
constexpr std::int32_t kTaskNodes = 16384;

/// The plan is the tree's final sizes (BinaryTree::final_size): a node becomes a final leaf where its
/// final size is 1 (an internal node kept as one has at least 3).
struct CollapsePlan {
    const BinaryTree& tree;
    const std::int32_t* leaf_prim;  ///< triangle of each intermediate leaf, in leaf order
    /// References per final leaf, before repeats are merged. In a tree numbered by leaf ranges the
    /// references under a node are its leaves' (binary_tree.hpp), which leaf_prim already lists in
    /// order: then this is leaf_prim itself and a leaf's references are sorted where they lie.
    std::int32_t* gathered;
    std::atomic<bool> merged{false};  ///< whether some leaf merged repeats (only with splitting)

    bool collapses(std::int32_t node) const { return tree.final_size[node] == 1; }
    bool in_place() const { return gathered == leaf_prim; }
};

/// Writes the triangle ids of the references under `node`, left to right, to `out`.
void gather_references(const BinaryTree& tree, const std::int32_t* leaf_prim, std::int32_t node, std::int32_t* out,
                       std::vector<std::int32_t>& walk) {
    std::int32_t n = 0;
    walk.assign(1, node);
    while (!walk.empty()) {
        const std::int32_t v = walk.back();
        walk.pop_back();
        if (tree.is_leaf(v)) {
            out[n++] = leaf_prim[v - tree.num_internal()];
        } else {
            walk.push_back(tree.right[v]);
            walk.push_back(tree.left[v]);
        }
    }
}

/// Emits the final subtree of intermediate node `node` at pre-order index `index`, its references from
/// `ref_offset` on: a left child follows its parent, a right child follows the left child's subtree, and
/// reference ranges follow the same left-to-right order. Large child subtrees become tasks. Every field
/// of every final node is written here.
void emit_subtree(CollapsePlan& plan, Bvh& out, std::int32_t node, std::int32_t index, std::int32_t ref_offset) {
    struct Item {
        std::int32_t node, index, ref_offset;
    };
    const BinaryTree& tree = plan.tree;
    std::vector<Item> stack{{node, index, ref_offset}};
    std::vector<std::int32_t> walk;
    while (!stack.empty()) {
        const Item it = stack.back();
        stack.pop_back();
        out.box[it.index] = tree.box[it.node];
        out.prim_start[it.index] = it.ref_offset;
        if (plan.collapses(it.node)) {
            const std::int32_t n = tree.count[it.node];
            std::int32_t* ids = plan.gathered + it.ref_offset;
            if (!plan.in_place()) {
                if (tree.is_leaf(it.node))
                    ids[0] = plan.leaf_prim[it.node - tree.num_internal()];
                else
                    gather_references(tree, plan.leaf_prim, it.node, ids, walk);
            }
            const std::int32_t kept = sort_and_merge(ids, n);
            out.left[it.index] = -1;
            out.right[it.index] = -1;
            out.prim_count[it.index] = kept;
            if (kept < n) plan.merged.store(true, std::memory_order_relaxed);
            continue;
        }
        const std::int32_t l = tree.left[it.node], r = tree.right[it.node];
        const Item children[2] = {{r, it.index + 1 + tree.final_size[l], it.ref_offset + tree.count[l]},
                                  {l, it.index + 1, it.ref_offset}};
        out.left[it.index] = children[1].index;
        out.right[it.index] = children[0].index;
        out.prim_count[it.index] = 0;
        for (const Item& c : children) {
            if (tree.final_size[c.node] >= kTaskNodes) {
#pragma omp task default(shared) firstprivate(c)
                emit_subtree(plan, out, c.node, c.index, c.ref_offset);
            } else {
                stack.push_back(c);
            }
        }
    }
}

/// Closes the slots that merged repeats left empty (none without splitting). Leaves' slots lie in pre-order,
/// so a leaf's slots end where the next node's range starts; every node's subtree follows it in pre-order,
/// so subtracting the slots freed before a node moves its range.
void compact_merged(const NoInitVector<std::int32_t>& gathered, Bvh& out, int threads) {
    const std::int64_t num_final = static_cast<std::int64_t>(out.box.size());
    const std::int32_t num_slots = static_cast<std::int32_t>(gathered.size());
    NoInitVector<std::int32_t> freed(static_cast<std::size_t>(num_final));
    ChunkedPrefixSum freed_before(num_final, threads);
    const std::int64_t total = freed_before.sum([&](std::int64_t i) {
        const std::int32_t next = i + 1 < num_final ? out.prim_start[i + 1] : num_slots;
        freed[i] = out.left[i] < 0 ? (next - out.prim_start[i]) - out.prim_count[i] : 0;
        return freed[i];
    });
    out.prim_ids.resize(gathered.size() - static_cast<std::size_t>(total));
    freed_before.each([&](std::int64_t i) { return freed[i]; },
                      [&](std::int64_t i, std::int64_t before) {
                          const std::int32_t old_start = out.prim_start[i];
                          out.prim_start[i] = static_cast<std::int32_t>(old_start - before);
                          if (out.left[i] < 0)
                              std::copy(gathered.begin() + old_start, gathered.begin() + old_start + out.prim_count[i],
                                        out.prim_ids.begin() + out.prim_start[i]);
                      });
}

}  // namespace

void leaf_collapse(const BinaryTree& tree, const References& refs, Bvh& out, int threads) {
    out.resize_nodes(0);
    out.prim_ids.clear();
    const std::int32_t m = tree.num_leaves;
    if (m == 0) return;

    NoInitVector<std::int32_t> leaf_prim(static_cast<std::size_t>(m));
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::int32_t k = 0; k < m; ++k) leaf_prim[k] = refs.prim[tree.leaf_ref[k]];
    NoInitVector<std::int32_t> gathered;
    if (!tree.range_numbered) gathered.resize(static_cast<std::size_t>(tree.count[0]));
    NoInitVector<std::int32_t>& slots = tree.range_numbered ? leaf_prim : gathered;

    const std::int32_t num_final = tree.final_size[0];
    out.resize_nodes(num_final);
    CollapsePlan plan{tree, leaf_prim.data(), slots.data()};
#pragma omp parallel num_threads(threads)
#pragma omp single
    emit_subtree(plan, out, 0, 0, 0);

    if (plan.merged.load(std::memory_order_relaxed))
        compact_merged(slots, out, threads);
    else
        out.prim_ids = std::move(slots);
}

}  // namespace trbvh::cpu
