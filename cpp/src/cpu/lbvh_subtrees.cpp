#include "cpu/lbvh_subtrees.hpp"

#include <algorithm>
#include <atomic>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <thread>
#include <vector>

#include "cpu/leaf_collapse.hpp"
#include "trbvh/core/hd.hpp"
#include "trbvh/core/karras_hierarchy.hpp"

namespace trbvh::cpu {

namespace {

/// Subtrees over fewer leaves than this are built, fitted and emitted by one thread each: their nodes
/// (about 110 bytes a leaf in the workspace) stay in a core's L2 cache.
constexpr std::int32_t kSubtreeLeaves = 4096;

/// Leaves ahead whose reference box is prefetched: the boxes are read in sorted order, scattered in memory.
constexpr std::int32_t kPrefetchLeaves = 16;

/// What a node's parent needs from it: its box, N(n) and C(n) of Eq. 2, and its size after the collapse.
struct Fit {
    Aabb box;
    float cost;
    std::int32_t count;
    std::int32_t final_size;
};

inline Fit fit_leaf(const Aabb& box, const SahParams& sah) {
    return {box, collapsed_cost(sah, box.half_area(), 1), 1, 1};
}

/// Eq. 2 for an internal node over `l` and `r`, as refit_node has it.
inline Fit fit_parent(const Fit& l, const Fit& r, const SahParams& sah) {
    Fit f;
    f.box = merge(l.box, r.box);
    f.count = l.count + r.count;
    const SubtreeCost c = subtree_choice(sah, f.box.half_area(), f.count, l.cost, r.cost);
    f.cost = c.cost;
    f.final_size = c.as_leaf ? 1 : 1 + l.final_size + r.final_size;
    return f;
}

/// The split of the node over the sorted keys [first, last], first < last: the last leaf of its left child.
/// With the index appended, the keys are distinct and sorted, and the node splits where their highest
/// differing bit turns from 0 to 1: the split Karras 2012 (§4) finds from δ.
std::int32_t radix_split(const std::uint64_t* keys, std::int32_t first, std::int32_t last) {
    const std::uint64_t key_first = keys[first], key_last = keys[last];
    if (key_first == key_last) {  // all keys equal: the indices' highest differing bit decides
        const int bit = 31 - clz32(static_cast<std::uint32_t>(first) ^ static_cast<std::uint32_t>(last));
        return ((last >> bit) << bit) - 1;
    }
    const int bit = 63 - clz64(key_first ^ key_last);
    const std::uint64_t threshold = (key_last >> bit) << bit;  // the right child's smallest possible key
    // The first key of (first, last] at or above the threshold, by a binary search whose steps are selects.
    const std::uint64_t* base = keys + first + 1;
    std::int32_t n = last - first;
    while (n > 1) {
        const std::int32_t half = n / 2;
        base = base[half - 1] < threshold ? base + half : base;
        n -= half;
    }
    return static_cast<std::int32_t>(base - keys) + (*base < threshold ? 1 : 0) - 1;
}

/// A subtree over the leaves [first, last] below the top of the tree, its root's id in Karras numbering
/// (binary_tree.hpp) beside it.
struct Subtree {
    std::int32_t first, last, root_id;
    std::int32_t top_before;  ///< top nodes before it in pre-order
    Fit fit;
    std::int32_t kept;  ///< references it holds after repeats are merged
    std::int32_t node_offset = -1;  ///< where its root lands in the final BVH
};

/// A node over at least kSubtreeLeaves leaves. A child is a top node (its index, >= 0) or a subtree (~index).
struct TopNode {
    std::int32_t first, last, id;
    std::int32_t child[2];
    Fit fit;
};

/// The top of the tree, from the root down to the subtrees: top nodes in pre-order, subtrees left to right.
struct TopPart {
    std::vector<TopNode> top;
    std::vector<Subtree> subtrees;

    const Fit& fit_of(std::int32_t ref) const {
        return ref >= 0 ? top[static_cast<std::size_t>(ref)].fit : subtrees[static_cast<std::size_t>(~ref)].fit;
    }
    std::int32_t id_of(std::int32_t ref) const {
        return ref >= 0 ? top[static_cast<std::size_t>(ref)].id : subtrees[static_cast<std::size_t>(~ref)].root_id;
    }
};

/// Splits the tree over the m sorted keys from the root down until the nodes have fewer than
/// kSubtreeLeaves leaves. A node's id follows Karras numbering: a left child's is its last leaf, a right
/// child's its first, a leaf's m-1 plus its position.
TopPart split_top(const std::uint64_t* keys, std::int32_t m) {
    TopPart part;
    struct Pending {
        std::int32_t first, last, id, parent, side;
    };
    std::vector<Pending> pending{{0, m - 1, 0, -1, 0}};
    while (!pending.empty()) {
        const Pending p = pending.back();
        pending.pop_back();
        std::int32_t ref;
        if (p.last - p.first + 1 < kSubtreeLeaves) {
            ref = ~static_cast<std::int32_t>(part.subtrees.size());
            part.subtrees.push_back({p.first, p.last, p.first == p.last ? m - 1 + p.first : p.id,
                                      static_cast<std::int32_t>(part.top.size()), {}, 0});
        } else {
            ref = static_cast<std::int32_t>(part.top.size());
            part.top.push_back({p.first, p.last, p.id, {0, 0}, {}});
            const std::int32_t s = radix_split(keys, p.first, p.last);
            pending.push_back({s + 1, p.last, s + 1, ref, 1});
            pending.push_back({p.first, s, s, ref, 0});
        }
        if (p.parent >= 0) part.top[static_cast<std::size_t>(p.parent)].child[p.side] = ref;
    }
    return part;
}

/// One thread's nodes of the subtree it works on, by leaf positions within it: leaf k at k, and the internal
/// node that splits after leaf k (every internal node splits after exactly one leaf) at kSubtreeLeaves + k, so
/// that a child, leaf or not, is one index into one array.
struct Workspace {
    static constexpr std::int32_t kInner = kSubtreeLeaves;
    std::vector<Fit> fit = std::vector<Fit>(2 * kSubtreeLeaves);
    std::vector<std::int32_t> left = std::vector<std::int32_t>(kSubtreeLeaves),
                              right = std::vector<std::int32_t>(kSubtreeLeaves),
                              lo = std::vector<std::int32_t>(kSubtreeLeaves),  ///< an internal node's first leaf
                              id = std::vector<std::int32_t>(kSubtreeLeaves);  ///< an internal node's Karras id
    /// The right spine of the tree built so far: its internal nodes and their δ.
    std::vector<std::int32_t> spine = std::vector<std::int32_t>(kSubtreeLeaves),
                              spine_delta = std::vector<std::int32_t>(kSubtreeLeaves);
    struct Frame {
        std::int32_t node, first, last, index;  ///< a node, its leaves and its final pre-order index
    };
    /// A pre-order walk holds at most one frame per level and the current one.
    std::vector<Frame> stack = std::vector<Frame>(kSubtreeLeaves + 1);
};

/// Builds the subtree over the n keys from `first` on (leaf fits already in the workspace) and fits it (Eq. 2);
/// returns its root. A node's split is the one of least δ in its range, so the tree is the Cartesian tree of the
/// adjacent keys' δ, built left to right with a stack (the right spine, δ rising to the top): a node leaves the
/// spine, complete and fitted, when a split of lower δ comes, which takes it as its left child.
/// attach(node, first, last, as_left) is called when a complete node (leaf or internal, its leaves [first,
/// last] within the subtree) gets its parent; the root gets none.
template <class Attach>
std::int32_t build_cartesian(const std::uint64_t* keys, std::int32_t first, std::int32_t n, const SahParams& sah,
                             Workspace& ws, Attach&& attach) {
    constexpr std::int32_t kInner = Workspace::kInner;
    Fit* fit = ws.fit.data();
    std::int32_t done = 0, done_lo = 0;  // the complete subtree that ends at the current leaf, and its first leaf
    std::int32_t height = 0;
    auto close = [&](std::int32_t last) {  // the spine's top takes `done` as its right child
        const std::int32_t p = ws.spine[--height];
        attach(done, done_lo, last, false);
        ws.right[p] = done;
        fit[kInner + p] = fit_parent(fit[ws.left[p]], fit[done], sah);
        done = kInner + p;
        done_lo = ws.lo[p];
    };
    for (std::int32_t i = 0; i + 1 < n; ++i) {
        const std::int32_t k = first + i;
        const int d = karras_delta(keys, first + n, keys[k], k, k + 1);  // δ of adjacent keys k and k+1
        while (height > 0 && ws.spine_delta[height - 1] > d) close(i);
        attach(done, done_lo, i, true);
        ws.left[i] = done;
        ws.lo[i] = done_lo;
        ws.spine[height] = i;
        ws.spine_delta[height++] = d;
        done = i + 1;
        done_lo = i + 1;
    }
    while (height > 0) close(n - 1);
    return done;
}

/// Where each subtree's nodes begin in the final BVH, handed from one subtree to the next left to right: slot i
/// gets the final nodes of subtrees 0..i (-1 until then). Top nodes before subtree i in pre-order come first, as
/// long as no top node collapses into a leaf; lbvh_subtrees checks that at the end.
class NodeOffsets {
public:
    explicit NodeOffsets(std::size_t n) : done_(new std::atomic<std::int32_t>[n]) {
        for (std::size_t i = 0; i < n; ++i) done_[i].store(-1, std::memory_order_relaxed);
    }
    /// The final nodes of subtrees 0..i-1, once their fits are known; then publishes subtree i's with its size.
    std::int32_t take(std::size_t i, std::int32_t size) {
        std::int32_t before = 0;
        if (i > 0)
            while ((before = done_[i - 1].load(std::memory_order_acquire)) < 0) std::this_thread::yield();
        done_[i].store(before + size, std::memory_order_release);
        return before;
    }

private:
    std::unique_ptr<std::atomic<std::int32_t>[]> done_;
};

/// Builds subtree `i` from its keys and fits it (Eq. 2), then emits it in pre-order into the final BVH, its
/// leaves' references sorted and repeats merged as leaf_collapse does. Its references go to prim_ids from its
/// first leaf's position on; prim_start counts from there too, which lbvh_subtrees corrects where repeats were
/// merged before.
void build_subtree(std::size_t i, std::vector<Subtree>& subtrees, const std::uint64_t* keys,
                   const std::int32_t* sorted_refs, const References& refs, const SahParams& sah, Bvh& out,
                   NodeOffsets& offsets, Workspace& ws) {
    Subtree& t = subtrees[i];
    const std::int32_t first = t.first, n = t.last - t.first + 1;
    std::int32_t* prim_ids = out.prim_ids.data();
    for (std::int32_t k = 0; k < n; ++k) {
        if (k + kPrefetchLeaves < n) __builtin_prefetch(&refs.box[sorted_refs[first + k + kPrefetchLeaves]]);
        const std::int32_t r = sorted_refs[first + k];
        ws.fit[k] = fit_leaf(refs.box[r], sah);
        prim_ids[first + k] = refs.prim[r];
    }
    const auto no_ids = [](std::int32_t, std::int32_t, std::int32_t, bool) {};  // the final BVH numbers its own
    const std::int32_t root = build_cartesian(keys, first, n, sah, ws, no_ids);
    const Fit* fit = ws.fit.data();
    constexpr std::int32_t kInner = Workspace::kInner;
    t.fit = fit[root];
    const std::int32_t base = t.top_before + offsets.take(i, t.fit.final_size);
    t.node_offset = base;

    // Pre-order: a left child follows its parent, a right child the left child's subtree; `q` runs over the
    // references left to right, behind the slots it reads from once repeats have been merged.
    std::int32_t q = first;
    Workspace::Frame* stack = ws.stack.data();
    std::int32_t top = 0;
    stack[top++] = {root, 0, n - 1, 0};
    while (top > 0) {
        const Workspace::Frame f = stack[--top];
        const Fit& node = fit[f.node];
        const std::int32_t at = base + f.index;
        out.box[at] = node.box;
        out.prim_start[at] = q;
        if (node.final_size == 1) {
            std::int32_t* ids = prim_ids + first + f.first;
            const std::int32_t kept = sort_and_merge(ids, f.last - f.first + 1);
            if (q < first + f.first) std::copy(ids, ids + kept, prim_ids + q);
            out.left[at] = -1;
            out.right[at] = -1;
            out.prim_count[at] = kept;
            q += kept;
            continue;
        }
        const std::int32_t s = f.node - kInner, l = ws.left[s], r = ws.right[s];
        const std::int32_t right_index = f.index + 1 + fit[l].final_size;
        out.left[at] = at + 1;
        out.right[at] = base + right_index;
        out.prim_count[at] = 0;
        stack[top++] = {r, s + 1, f.last, right_index};
        stack[top++] = {l, f.first, s, f.index + 1};
    }
    t.kept = q - first;
}

/// Writes one fitted node of the intermediate tree at its id (Eq. 2's N(n), C(n) and final size with it).
void write_tree_node(BinaryTree& tree, std::int32_t id, const Fit& fit) {
    tree.box[id] = fit.box;
    tree.area[id] = fit.box.half_area();
    tree.count[id] = fit.count;
    tree.cost[id] = fit.cost;
    tree.final_size[id] = fit.final_size;
}

/// Links internal node `id` to its children.
void link_tree_node(BinaryTree& tree, std::int32_t id, std::int32_t left, std::int32_t right) {
    tree.left[id] = left;
    tree.right[id] = right;
    tree.parent[left] = id;
    tree.parent[right] = id;
}

/// Builds and fits subtree `t` into the intermediate tree, every node at its Karras id, as Karras 2012's node
/// by node search (core/karras_hierarchy.hpp, which the CUDA backend runs) and bottom_up_fit give.
void build_tree_subtree(Subtree& t, const std::uint64_t* keys, const std::int32_t* sorted_refs, const References& refs,
                        const SahParams& sah, BinaryTree& tree, Workspace& ws) {
    constexpr std::int32_t kInner = Workspace::kInner;
    const std::int32_t first = t.first, n = t.last - t.first + 1, leaf_base = tree.num_internal() + first;
    for (std::int32_t k = 0; k < n; ++k) {
        if (k + kPrefetchLeaves < n) __builtin_prefetch(&refs.box[sorted_refs[first + k + kPrefetchLeaves]]);
        const std::int32_t r = sorted_refs[first + k];
        ws.fit[k] = fit_leaf(refs.box[r], sah);
        tree.leaf_ref[first + k] = r;
        write_tree_node(tree, leaf_base + k, ws.fit[k]);
    }
    const auto id_of = [&](std::int32_t node) { return node < kInner ? leaf_base + node : ws.id[node - kInner]; };
    const auto place = [&](std::int32_t node, std::int32_t id) {
        const std::int32_t s = node - kInner;
        ws.id[s] = id;
        write_tree_node(tree, id, ws.fit[node]);
        link_tree_node(tree, id, id_of(ws.left[s]), id_of(ws.right[s]));
    };
    // An internal node's id is known once it has its parent: its last leaf as a left child, its first as a right.
    const std::int32_t root = build_cartesian(
        keys, first, n, sah, ws, [&](std::int32_t node, std::int32_t lo, std::int32_t hi, bool as_left) {
            if (node >= kInner) place(node, first + (as_left ? hi : lo));
        });
    if (root >= kInner) place(root, t.root_id);
    t.fit = ws.fit[root];
}

}  // namespace

void lbvh_subtrees(const NoInitVector<std::uint64_t>& sorted_codes, const NoInitVector<std::int32_t>& sorted_refs,
                   const References& refs, const SahParams& sah, Bvh& out, int threads, StageTimer& timer) {
    out.resize_nodes(0);
    out.prim_ids.clear();
    const std::int32_t m = static_cast<std::int32_t>(sorted_codes.size());
    if (m == 0) {
        timer.lap("subtrees");
        timer.lap("top");
        return;
    }
    const std::uint64_t* keys = sorted_codes.data();

    TopPart part = split_top(keys, m);
    std::vector<TopNode>& top = part.top;
    std::vector<Subtree>& subtrees = part.subtrees;

    // Every subtree emits its nodes at their final place, which the fits of the subtrees to its left decide;
    // the arrays are sized for the largest tree and cut to the final one's size at the end.
    out.resize_nodes(static_cast<std::size_t>(2 * m - 1));
    out.prim_ids.resize(static_cast<std::size_t>(m));
    NodeOffsets offsets(subtrees.size());
    std::atomic<std::size_t> next{0};  // subtrees are taken left to right, so each one's left neighbour is under way
#pragma omp parallel num_threads(threads)
    {
        Workspace ws;
        for (std::size_t i; (i = next.fetch_add(1, std::memory_order_relaxed)) < subtrees.size();)
            build_subtree(i, subtrees, keys, sorted_refs.data(), refs, sah, out, offsets, ws);
    }
    timer.lap("subtrees");

    // Fit the top, then place it: pre-order indices and reference offsets, left to right.
    auto fit_of = [&](std::int32_t ref) -> const Fit& { return part.fit_of(ref); };
    for (auto it = top.rbegin(); it != top.rend(); ++it)
        it->fit = fit_parent(fit_of(it->child[0]), fit_of(it->child[1]), sah);
    if (std::any_of(top.begin(), top.end(), [](const TopNode& node) { return node.fit.final_size == 1; })) {
        // Eq. 2 collapses a node above the subtrees (a huge pile of like triangles): the subtrees' places
        // were wrong. Take the other road, the intermediate tree and the leaf collapse, which agree otherwise.
        BinaryTree tree;
        lbvh_tree(sorted_codes, sorted_refs, refs, sah, tree, threads, timer);
        leaf_collapse(tree, refs, out, threads);
        timer.lap("top");
        return;
    }
    const std::int32_t num_final = top.empty() ? subtrees[0].fit.final_size : top[0].fit.final_size;
    std::int32_t q = 0;
    bool merged = false;  // whether some subtree merged repeats, so that those to its right move their references
    std::vector<std::int32_t> prim_offset(subtrees.size());
    struct Place {
        std::int32_t ref, index;
    };
    std::vector<Place> walk{{top.empty() ? ~0 : 0, 0}};
    while (!walk.empty()) {
        const Place p = walk.back();
        walk.pop_back();
        if (p.ref < 0) {
            const Subtree& t = subtrees[static_cast<std::size_t>(~p.ref)];
            if (t.node_offset != p.index) throw std::logic_error("lbvh_subtrees: a subtree emitted out of place");
            prim_offset[static_cast<std::size_t>(~p.ref)] = q;
            merged = merged || q != t.first;
            q += t.kept;
            continue;
        }
        const TopNode& node = top[static_cast<std::size_t>(p.ref)];
        const std::int32_t right_index = p.index + 1 + fit_of(node.child[0]).final_size;
        out.box[p.index] = node.fit.box;
        out.prim_start[p.index] = q;
        out.left[p.index] = p.index + 1;
        out.right[p.index] = right_index;
        out.prim_count[p.index] = 0;
        walk.push_back({node.child[1], right_index});
        walk.push_back({node.child[0], p.index + 1});
    }
    out.resize_nodes(static_cast<std::size_t>(num_final));

    // Where repeats were merged (pre-splitting), the references of the subtrees to the right close up.
    if (merged) {
        for (std::size_t i = 0; i < subtrees.size(); ++i)
            std::memmove(out.prim_ids.data() + prim_offset[i], out.prim_ids.data() + subtrees[i].first,
                         sizeof(std::int32_t) * static_cast<std::size_t>(subtrees[i].kept));
        const std::int64_t num_subtrees = static_cast<std::int64_t>(subtrees.size());
#pragma omp parallel for num_threads(threads) schedule(static)
        for (std::int64_t i = 0; i < num_subtrees; ++i) {
            const Subtree& t = subtrees[static_cast<std::size_t>(i)];
            const std::int32_t shift = t.first - prim_offset[static_cast<std::size_t>(i)];
            for (std::int32_t j = t.node_offset; j < t.node_offset + t.fit.final_size; ++j) out.prim_start[j] -= shift;
        }
    }
    out.prim_ids.resize(static_cast<std::size_t>(q));
    timer.lap("top");
}

void lbvh_tree(const NoInitVector<std::uint64_t>& sorted_codes, const NoInitVector<std::int32_t>& sorted_refs,
               const References& refs, const SahParams& sah, BinaryTree& tree, int threads, StageTimer& timer) {
    const std::int32_t m = static_cast<std::int32_t>(sorted_codes.size());
    tree.resize(m);
    if (m == 0) {
        timer.lap("subtrees");
        timer.lap("top");
        return;
    }
    TopPart part = split_top(sorted_codes.data(), m);
    const std::int64_t num_subtrees = static_cast<std::int64_t>(part.subtrees.size());
#pragma omp parallel num_threads(threads)
    {
        Workspace ws;
#pragma omp for schedule(dynamic, 1)
        for (std::int64_t i = 0; i < num_subtrees; ++i)
            build_tree_subtree(part.subtrees[i], sorted_codes.data(), sorted_refs.data(), refs, sah, tree, ws);
    }
    timer.lap("subtrees");
    for (auto it = part.top.rbegin(); it != part.top.rend(); ++it) {
        it->fit = fit_parent(part.fit_of(it->child[0]), part.fit_of(it->child[1]), sah);
        write_tree_node(tree, it->id, it->fit);
        link_tree_node(tree, it->id, part.id_of(it->child[0]), part.id_of(it->child[1]));
    }
    tree.range_numbered = true;
    timer.lap("top");
}

}  // namespace trbvh::cpu
