#include "cpu/leaf_collapse.hpp"

#include <algorithm>
#include <atomic>

#include "trbvh/no_init_vector.hpp"

namespace trbvh::cpu {

namespace {

/// Subtrees of at least this many final nodes are emitted by a task of their own.
constexpr std::int32_t kTaskNodes = 16384;

/// The plan is the tree's final sizes (BinaryTree::final_size): a node becomes a final leaf where its
/// final size is 1 (an internal node kept as one has at least 3).
struct CollapsePlan {
    const BinaryTree& tree;
    NoInitVector<std::int32_t> leaf_prim;   ///< triangle of each intermediate leaf
    std::vector<std::int32_t> gathered;     ///< references per final leaf, before repeats are merged
    NoInitVector<std::int32_t> source;      ///< intermediate node of each final node
    std::atomic<bool> merged{false};        ///< whether some leaf merged repeats (only with splitting)

    bool collapses(std::int32_t node) const { return tree.final_size[node] == 1; }
};

/// Writes the triangle ids of the references under `node`, left to right, to `out`, sorted and with
/// repeats of one triangle merged; returns how many remain.
std::int32_t gather_leaf(const BinaryTree& tree, const std::int32_t* leaf_prim, std::int32_t node, std::int32_t* out,
                         std::vector<std::int32_t>& walk) {
    if (tree.is_leaf(node)) {
        out[0] = leaf_prim[node - tree.num_internal()];
        return 1;
    }
    std::int32_t n = 0;
    walk.assign(1, node);
    while (!walk.empty()) {
        std::int32_t v = walk.back();
        walk.pop_back();
        if (tree.is_leaf(v)) {
            out[n++] = leaf_prim[v - tree.num_internal()];
        } else {
            walk.push_back(tree.right[v]);
            walk.push_back(tree.left[v]);
        }
    }
    std::sort(out, out + n);
    return static_cast<std::int32_t>(std::unique(out, out + n) - out);
}

/// Emits the final subtree of intermediate node `node` at pre-order index `index`, its references from
/// `ref_offset` on: a left child follows its parent, a right child follows the left child's subtree, and
/// reference ranges follow the same left-to-right order. Large child subtrees become tasks.
void emit_subtree(CollapsePlan& plan, Bvh& out, std::int32_t node, std::int32_t index, std::int32_t ref_offset) {
    struct Item {
        std::int32_t node, index, ref_offset;
    };
    const BinaryTree& tree = plan.tree;
    std::vector<Item> stack{{node, index, ref_offset}};
    std::vector<std::int32_t> walk;
    while (!stack.empty()) {
        Item it = stack.back();
        stack.pop_back();
        plan.source[it.index] = it.node;
        out.box[it.index] = tree.box[it.node];
        out.prim_start[it.index] = it.ref_offset;
        if (plan.collapses(it.node)) {
            const std::int32_t kept = gather_leaf(tree, plan.leaf_prim.data(), it.node, &plan.gathered[it.ref_offset], walk);
            out.prim_count[it.index] = kept;
            if (kept < tree.count[it.node]) plan.merged.store(true, std::memory_order_relaxed);
            continue;
        }
        const std::int32_t l = tree.left[it.node], r = tree.right[it.node];
        const Item children[2] = {{r, it.index + 1 + tree.final_size[l], it.ref_offset + tree.count[l]},
                                  {l, it.index + 1, it.ref_offset}};
        out.left[it.index] = children[1].index;
        out.right[it.index] = children[0].index;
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

}  // namespace

void leaf_collapse(const BinaryTree& tree, const References& refs, Bvh& out, int threads) {
    out.box.clear();
    out.left.clear();
    out.right.clear();
    out.prim_start.clear();
    out.prim_count.clear();
    out.prim_ids.clear();
    const std::int32_t m = tree.num_leaves;
    if (m == 0) return;

    CollapsePlan plan{tree, {}, {}, {}, {}};
    plan.leaf_prim.resize(static_cast<std::size_t>(m));
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::int32_t k = 0; k < m; ++k) plan.leaf_prim[k] = refs.prim[tree.leaf_ref[k]];

    const std::int32_t num_final = tree.final_size[0];
    out.box.resize(num_final);
    out.left.assign(num_final, -1);
    out.right.assign(num_final, -1);
    out.prim_start.resize(num_final);
    out.prim_count.assign(num_final, 0);
    plan.source.resize(num_final);
    plan.gathered.resize(static_cast<std::size_t>(tree.count[0]));
#pragma omp parallel num_threads(threads)
#pragma omp single
    emit_subtree(plan, out, 0, 0, 0);

    if (!plan.merged.load(std::memory_order_relaxed)) {
        out.prim_ids = std::move(plan.gathered);
        return;
    }
    // Compact away the slots that merged repeats left empty (none without splitting). Every node's
    // subtree follows it in pre-order, so subtracting the slots freed before a node moves its range.
    std::vector<std::int32_t> freed(static_cast<std::size_t>(num_final) + 1, 0);
    for (std::int32_t i = 0; i < num_final; ++i) {
        const std::int32_t slots = plan.collapses(plan.source[i]) ? tree.count[plan.source[i]] : 0;
        freed[i + 1] = freed[i] + (slots - out.prim_count[i]);
    }
    out.prim_ids.resize(plan.gathered.size() - static_cast<std::size_t>(freed[num_final]));
    for (std::int32_t i = 0; i < num_final; ++i) {
        const std::int32_t old_start = out.prim_start[i];
        out.prim_start[i] = old_start - freed[i];
        if (plan.collapses(plan.source[i]))
            std::copy(plan.gathered.begin() + old_start, plan.gathered.begin() + old_start + out.prim_count[i],
                      out.prim_ids.begin() + out.prim_start[i]);
    }
}

}  // namespace trbvh::cpu
