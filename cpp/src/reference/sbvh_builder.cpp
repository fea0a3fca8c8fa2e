#include "reference/sbvh_builder.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <memory>

#include "cpu/bottom_up_fit.hpp"
#include "reference/object_split_sweep.hpp"
#include "reference/range_node_ids.hpp"
#include "reference/spatial_split.hpp"

namespace trbvh::cpu {

namespace {

/// Subtrees with at least this many references are handed to another task.
constexpr std::int32_t kTaskGrain = 4096;

/// A node still to be split: its references in the three sweep orders (ids are triangle ids, unique
/// within a node, since the two parts of a split reference go to different children), their bounds,
/// the extra references its subtree may still make, and its slot in the tree under construction.
struct NodeWork {
    SweepOrders orders;
    Aabb box;
    std::int64_t budget;
    std::int32_t slot;

    std::int32_t size() const { return static_cast<std::int32_t>(orders[0].size()); }
};

/// The tree under construction. Slots are taken from atomic counters, so their numbers depend on the
/// schedule; the final BinaryTree is numbered from the topology alone (to_binary_tree). A child code
/// >= 0 is an internal slot, ~k the leaf slot k.
struct SbvhState {
    std::vector<Triangle> triangles;
    SahParams sah;
    float min_overlap;  ///< α·A(root)
    std::vector<std::int32_t> left, right;
    std::vector<SweepItem> leaves;
    std::atomic<std::int32_t> num_internal{0}, num_leaves{0};
};

double sah_term(const Aabb& box, std::int64_t count) { return static_cast<double>(box.half_area()) * count; }

/// Whether SAH prefers a leaf of n references to the split of cost `split_cost` (A(L)·N(L) + A(R)·N(R)).
bool leaf_beats_split(const SahParams& sah, float area, std::int32_t n, double split_cost) {
    return static_cast<double>(sah.ct) * area * n <= static_cast<double>(sah.ci) * area + sah.ct * split_cost;
}

float overlap_area(const Aabb& a, const Aabb& b) {
    const Aabb both{vmax(a.lo, b.lo), vmin(a.hi, b.hi)};
    return both.is_empty() ? 0.0f : both.half_area();
}

/// The object split's children: the split axis's order is cut at the position, the other two orders
/// are partitioned stably around the first item of the right side.
void object_partition(const NodeWork& w, const ObjectSplit& split, NodeWork& l, NodeWork& r) {
    const std::vector<SweepItem>& cut = w.orders[split.axis];
    const SweepItem pivot = cut[split.position];
    for (int axis = 0; axis < 3; ++axis) {
        if (axis == split.axis) {
            l.orders[axis].assign(cut.begin(), cut.begin() + split.position);
            r.orders[axis].assign(cut.begin() + split.position, cut.end());
            continue;
        }
        l.orders[axis].reserve(split.position);
        r.orders[axis].reserve(cut.size() - split.position);
        for (const SweepItem& it : w.orders[axis])
            (sweep_before(it, pivot, split.axis) ? l.orders[axis] : r.orders[axis]).push_back(it);
    }
    l.box = bounds_of(l.orders[0].data(), l.size());
    r.box = bounds_of(r.orders[0].data(), r.size());
}

/// Where a reference goes in a spatial split: wholly below the plane, wholly above, or into both
/// children as its two clipped parts.
enum class Side : std::uint8_t { Below, Above, Both };

struct Straddler {
    std::int32_t id;
    Side side;
    Aabb below, above;
};

Side side_of(const Aabb& box, int axis, float position) {
    if (axis_of(box.hi, axis) <= position) return Side::Below;
    if (axis_of(box.lo, axis) >= position) return Side::Above;
    return Side::Both;
}

/// The spatial split's children, with reference unsplitting: each straddling reference, in the order
/// of orders[0], goes to whichever of "both sides, clipped", "below whole" and "above whole" costs the
/// least given the choices before it (an unsplit keeps the reference's box; ties prefer no duplicate).
/// At most w.budget references are duplicated; once it is spent the cheaper unsplit is taken. Returns
/// false, leaving l and r unfinished, when a side would be empty.
bool spatial_partition(const SbvhState& s, const NodeWork& w, const SpatialSplit& split, NodeWork& l, NodeWork& r,
                       std::int64_t& duplicated) {
    const int axis = split.axis;
    const float pos = split.position;
    Aabb lbox = Aabb::empty(), rbox = Aabb::empty();
    std::int64_t nl = 0, nr = 0;
    std::vector<Straddler> straddlers;
    for (const SweepItem& it : w.orders[0]) {
        const Side side = side_of(it.box, axis, pos);
        if (side == Side::Below) {
            lbox.grow(it.box);
            ++nl;
        } else if (side == Side::Above) {
            rbox.grow(it.box);
            ++nr;
        } else {
            straddlers.push_back({it.id, Side::Both, it.box, it.box});
        }
    }
    duplicated = 0;
    for (Straddler& st : straddlers) {
        const Aabb whole = st.below;
        split_reference(s.triangles.data(), {whole, st.id}, axis, pos, st.below, st.above);
        const double below_whole = sah_term(merge(lbox, whole), nl + 1) + sah_term(rbox, nr);
        const double above_whole = sah_term(lbox, nl) + sah_term(merge(rbox, whole), nr + 1);
        const double both = sah_term(merge(lbox, st.below), nl + 1) + sah_term(merge(rbox, st.above), nr + 1);
        const bool can_duplicate = duplicated < w.budget && !st.below.is_empty() && !st.above.is_empty();
        if (can_duplicate && both < below_whole && both < above_whole) {
            st.side = Side::Both;
            lbox.grow(st.below);
            rbox.grow(st.above);
            ++nl, ++nr, ++duplicated;
        } else if (below_whole <= above_whole) {
            st.side = Side::Below;
            st.below = whole;
            lbox.grow(whole);
            ++nl;
        } else {
            st.side = Side::Above;
            st.above = whole;
            rbox.grow(whole);
            ++nr;
        }
    }
    if (nl == 0 || nr == 0) return false;

    // Each child's orders: the references that keep their box keep their order; the clipped parts,
    // whose centroids moved, are sorted and merged in.
    std::sort(straddlers.begin(), straddlers.end(), [](const Straddler& a, const Straddler& b) { return a.id < b.id; });
    std::vector<SweepItem> clipped_below, clipped_above, kept;
    for (int a = 0; a < 3; ++a) {
        const auto before = [a](const SweepItem& x, const SweepItem& y) { return sweep_before(x, y, a); };
        std::vector<SweepItem> kept_below, kept_above;
        clipped_below.clear();
        clipped_above.clear();
        for (const SweepItem& it : w.orders[a]) {
            Side side = side_of(it.box, axis, pos);
            const Straddler* st = nullptr;
            if (side == Side::Both) {
                st = &*std::lower_bound(straddlers.begin(), straddlers.end(), it.id,
                                        [](const Straddler& x, std::int32_t id) { return x.id < id; });
                side = st->side;
            }
            if (side == Side::Below) {
                kept_below.push_back(it);
            } else if (side == Side::Above) {
                kept_above.push_back(it);
            } else {
                clipped_below.push_back({st->below, it.id});
                clipped_above.push_back({st->above, it.id});
            }
        }
        std::sort(clipped_below.begin(), clipped_below.end(), before);
        std::sort(clipped_above.begin(), clipped_above.end(), before);
        l.orders[a].resize(kept_below.size() + clipped_below.size());
        std::merge(kept_below.begin(), kept_below.end(), clipped_below.begin(), clipped_below.end(),
                   l.orders[a].begin(), before);
        r.orders[a].resize(kept_above.size() + clipped_above.size());
        std::merge(kept_above.begin(), kept_above.end(), clipped_above.begin(), clipped_above.end(),
                   r.orders[a].begin(), before);
    }
    l.box = lbox;
    r.box = rbox;
    return true;
}

/// The child code of a finished child: a leaf slot for one reference, else a new internal slot.
std::int32_t take_slot(SbvhState& s, NodeWork& child) {
    if (child.size() == 1) {
        const std::int32_t k = s.num_leaves.fetch_add(1, std::memory_order_relaxed);
        s.leaves[k] = child.orders[0][0];
        return ~k;
    }
    return child.slot = s.num_internal.fetch_add(1, std::memory_order_relaxed);
}

void build_subtree(SbvhState& s, std::unique_ptr<NodeWork> root) {
    std::vector<std::unique_ptr<NodeWork>> pending;
    pending.push_back(std::move(root));
    std::vector<float> scratch;
    while (!pending.empty()) {
        std::unique_ptr<NodeWork> w = std::move(pending.back());
        pending.pop_back();
        const std::int32_t n = w->size();
        scratch.resize(static_cast<std::size_t>(n));
        const ObjectSplit object =
            find_object_split({w->orders[0].data(), w->orders[1].data(), w->orders[2].data()}, n, scratch.data());

        // Stich et al.'s build ends in a leaf where SAH prefers one to splitting. This tree goes on to
        // single references for the Eq. 2 collapse, but duplicating references below a node whose leaf
        // beats its object split would mostly add references to what the collapse gathers into one
        // leaf: such a node passes no allowance on.
        if (leaf_beats_split(s.sah, w->box.half_area(), n, object.cost)) w->budget = 0;
        std::unique_ptr<NodeWork> l, r;
        std::int64_t duplicated = 0;
        if (w->budget > 0) {
            const SweepItem* cut = w->orders[object.axis].data();
            const float overlap = overlap_area(bounds_of(cut, object.position),
                                               bounds_of(cut + object.position, n - object.position));
            const SpatialSplit split = overlap > s.min_overlap
                                           ? find_spatial_split(w->orders[0].data(), n, w->box, s.triangles.data())
                                           : SpatialSplit{};
            if (split.found && split.cost < object.cost) {
                l = std::make_unique<NodeWork>();
                r = std::make_unique<NodeWork>();
                if (!spatial_partition(s, *w, split, *l, *r, duplicated)) {
                    l.reset();
                    duplicated = 0;
                }
            }
        }
        if (!l) {
            l = std::make_unique<NodeWork>();
            r = std::make_unique<NodeWork>();
            object_partition(*w, object, *l, *r);
        }
        w->orders = {};

        // The allowance left after this split, divided in proportion to the children's references.
        const std::int64_t rest = w->budget - duplicated;
        l->budget = rest * l->size() / (l->size() + r->size());
        r->budget = rest - l->budget;
        s.left[w->slot] = take_slot(s, *l);
        s.right[w->slot] = take_slot(s, *r);
        for (std::unique_ptr<NodeWork>* child : {&l, &r}) {
            if ((*child)->size() == 1) continue;
            if ((*child)->size() >= kTaskGrain) {
                NodeWork* task_work = child->release();
#pragma omp task default(none) firstprivate(task_work) shared(s)
                build_subtree(s, std::unique_ptr<NodeWork>(task_work));
            } else {
                pending.push_back(std::move(*child));
            }
        }
    }
}

/// Numbers the finished tree in the BinaryTree layout (range_node_ids.hpp), leaves left to right, and
/// lists the references in that order.
void to_binary_tree(const SbvhState& s, BinaryTree& tree, References& refs) {
    const std::int32_t m = s.num_leaves.load();
    const std::int32_t internal = s.num_internal.load();
    // A slot is taken after its parent's, so a reverse pass sees children before parents.
    std::vector<std::int32_t> leaf_count(static_cast<std::size_t>(internal));
    const auto count_of = [&](std::int32_t code) { return code < 0 ? 1 : leaf_count[code]; };
    for (std::int32_t i = internal - 1; i >= 0; --i) leaf_count[i] = count_of(s.left[i]) + count_of(s.right[i]);

    tree.resize(m);
    refs.box.resize(static_cast<std::size_t>(m));
    refs.prim.resize(static_cast<std::size_t>(m));
    const auto place_leaf = [&](std::int32_t code, std::int32_t k) {
        const SweepItem& it = s.leaves[~code];
        refs.box[k] = it.box;
        refs.prim[k] = it.id;
        tree.leaf_ref[k] = k;
    };
    if (m == 1) {
        place_leaf(~0, 0);
        return;
    }
    struct Visit {
        std::int32_t code, begin, node;
    };
    std::vector<Visit> stack{{0, 0, 0}};
    while (!stack.empty()) {
        const Visit v = stack.back();
        stack.pop_back();
        const std::int32_t mid = v.begin + count_of(s.left[v.code]);
        const std::int32_t end = v.begin + leaf_count[v.code];
        std::int32_t left, right;
        link_children(tree, v.node, v.begin, mid, end, left, right);
        for (const Visit child : {Visit{s.left[v.code], v.begin, left}, Visit{s.right[v.code], mid, right}}) {
            if (child.code < 0)
                place_leaf(child.code, child.begin);
            else
                stack.push_back(child);
        }
    }
}

}  // namespace

void build_sbvh_tree(const MeshView& mesh, References& refs, const BuildConfig& config, int threads,
                     BinaryTree& tree, StageTimer& timer) {
    const std::int32_t m = static_cast<std::int32_t>(refs.size());
    if (m == 0) {
        tree.resize(0);
        return;
    }
    const std::int64_t budget =
        static_cast<std::int64_t>(std::floor(static_cast<double>(config.sbvh_reference_limit - 1) * m));
    const std::int64_t max_refs = m + budget;

    auto root = std::make_unique<NodeWork>();
    std::vector<SweepItem> items(refs.size());
    for (std::int32_t i = 0; i < m; ++i) items[i] = {refs.box[i], refs.prim[i]};
    root->orders = sorted_by_centroid(items, threads);
    items = {};
    root->box = bounds_of(root->orders[0].data(), m);
    root->budget = budget;
    root->slot = 0;
    timer.lap("sort");

    SbvhState state{triangle_corners(mesh, threads), config.sah, config.sbvh_alpha * root->box.half_area(),
                    {}, {}, {}};
    state.left.resize(static_cast<std::size_t>(max_refs));
    state.right.resize(static_cast<std::size_t>(max_refs));
    state.leaves.resize(static_cast<std::size_t>(max_refs));
    if (m == 1) {
        state.leaves[0] = root->orders[0][0];
        state.num_leaves = 1;
    } else {
        state.num_internal = 1;
#pragma omp parallel num_threads(threads)
#pragma omp single
        build_subtree(state, std::move(root));
    }
    timer.lap("sbvh");
    to_binary_tree(state, tree, refs);
    timer.lap("layout");
    tree.range_numbered = true;  // link_children numbers by leaf ranges
    bottom_up_fit(tree, refs, config.sah, threads);
    timer.lap("fit");
}

}  // namespace trbvh::cpu
