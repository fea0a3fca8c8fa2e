#include "cpu/trace_copy.hpp"

#include <algorithm>
#include <vector>

#include "cpu/chunked_prefix_sum.hpp"

namespace trbvh::cpu {

namespace {

/// Whether the triangle's cross product is exactly zero. In double precision the differences of float
/// coordinates and their products are exact (for all but extreme exponent ranges), so this is the true
/// answer, not a rounded one.
bool zero_area(const Vec3& a, const Vec3& b, const Vec3& c) {
    const double e1x = double(b.x) - a.x, e1y = double(b.y) - a.y, e1z = double(b.z) - a.z;
    const double e2x = double(c.x) - a.x, e2y = double(c.y) - a.y, e2z = double(c.z) - a.z;
    return e1y * e2z == e1z * e2y && e1z * e2x == e1x * e2z && e1x * e2y == e1y * e2x;
}

}  // namespace

TraceCopy make_trace_copy(const Bvh& bvh, const MeshView& mesh, int threads) {
    TraceCopy out;
    const std::int64_t num_nodes = static_cast<std::int64_t>(bvh.num_nodes());
    if (num_nodes == 0) return out;

    // Triangles in reference order, so that a leaf's triangles are contiguous. A zero-area triangle is
    // collapsed to its first corner: its edge functions are then exactly 0 for every ray and det = 0,
    // whereas a sliver of collinear corners could still pass the test through rounding.
    const std::int64_t num_refs = static_cast<std::int64_t>(bvh.prim_ids.size());
    out.triangles.resize(static_cast<std::size_t>(num_refs));
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::int64_t r = 0; r < num_refs; ++r) {
        const std::size_t f = static_cast<std::size_t>(bvh.prim_ids[r]);
        Vec3 v[3] = {mesh.vertex(mesh.index(f, 0)), mesh.vertex(mesh.index(f, 1)), mesh.vertex(mesh.index(f, 2))};
        if (zero_area(v[0], v[1], v[2])) v[1] = v[2] = v[0];
        Triangle& t = out.triangles[r];
        for (int j = 0; j < 3; ++j) {
            t.corner[j][0] = v[j].x;
            t.corner[j][1] = v[j].y;
            t.corner[j][2] = v[j].z;
        }
    }

    out.stack_size = std::max(1, bvh.depth());
    if (bvh.is_leaf(0)) {
        // One node: the root leaf beside an empty box that no ray enters (its child repeats the leaf).
        const std::int32_t start = bvh.prim_start[0], count = bvh.prim_count[0];
        TraceNode root{{}, {start, start}, {count, count}};
        set_child_box(root, 0, bvh.box[0]);
        set_child_box(root, 1, Aabb::empty());
        out.nodes.push_back(root);
        return out;
    }

    // Internal nodes keep their pre-order; leaves become links in their parents. index[i], node i's place
    // among the internal nodes, by a chunked prefix sum.
    NoInitVector<std::int32_t> index(static_cast<std::size_t>(num_nodes));
    const auto internal = [&](std::int64_t i) { return bvh.is_leaf(static_cast<std::int32_t>(i)) ? 0 : 1; };
    ChunkedPrefixSum internal_before(num_nodes, threads);
    const std::int64_t num_internal = internal_before.sum(internal);
    internal_before.each(internal, [&](std::int64_t i, std::int64_t before) {
        index[i] = internal(i) ? static_cast<std::int32_t>(before) : -1;
    });
    out.nodes.resize(static_cast<std::size_t>(num_internal));
#pragma omp parallel for num_threads(threads) schedule(static)
    for (std::int64_t i = 0; i < num_nodes; ++i) {
        if (index[i] < 0) continue;
        TraceNode& node = out.nodes[index[i]];
        const std::int32_t kids[2] = {bvh.left[i], bvh.right[i]};
        for (int s = 0; s < 2; ++s) {
            const std::int32_t c = kids[s];
            set_child_box(node, s, bvh.box[c]);
            node.child[s] = bvh.is_leaf(c) ? bvh.prim_start[c] : index[c];
            node.count[s] = bvh.is_leaf(c) ? bvh.prim_count[c] : 0;
        }
    }
    return out;
}

}  // namespace trbvh::cpu
