// The CPU build pipeline (paper Fig. 3): references ─▶ intermediate tree by the chosen builder ─▶
// leaf collapse (§3.1) ─▶ final BVH. The plain LBVH builds, fits and collapses its tree in one pass over
// subtrees (cpu/lbvh_subtrees.hpp), into the same final BVH.
#include "trbvh/build.hpp"

#include "cpu/lbvh_builder.hpp"
#include "cpu/leaf_collapse.hpp"
#include "cpu/parallel.hpp"
#include "cpu/presplit.hpp"
#include "cpu/lazy_trace_copy.hpp"
#include "cpu/treelet_optimization.hpp"
#include "cpu/triangle_references.hpp"
#include "reference/sbvh_builder.hpp"
#include "reference/sweep_sah_builder.hpp"
#include "trbvh/valid_triangles.hpp"

namespace trbvh {

Bvh build(const MeshView& input, const BuildConfig& config) {
    config.validate();
    const int threads = cpu::resolve_threads(config.threads);

    Bvh out;
    cpu::StageTimer timer(out.stage_ms);
    // Skip: the builders see only the valid triangles, renumbered; prim_ids are mapped back at the end.
    ValidTriangles valid;
    if (config.invalid == InvalidTriangles::Skip) {
        valid = valid_triangles(input, threads);
    } else {
        validate_mesh(input, threads);
        valid.input = input;
    }
    timer.lap("validate");
    const MeshView mesh = valid.mesh();
    out.sah = config.sah;
    out.builder = builder_name(config.builder);
    out.num_triangles = mesh.num_faces;
    out.num_skipped = valid.num_skipped;

    cpu::References refs = cpu::triangle_references(mesh, threads);
    timer.lap("references");
    if (config.split_budget > 0) {  // §5; validate() admits it only for the builders that take it
        refs = cpu::presplit(mesh, refs, config.split_budget, threads);
        timer.lap("presplit");
    }
    cpu::BinaryTree tree;
    switch (config.builder) {
        case Builder::Lbvh:  // straight to the final BVH, collapse included
            cpu::build_lbvh(refs, config, threads, out, timer);
            break;
        case Builder::Trbvh:  // §3.1, Fig. 3: the LBVH, then rounds of treelet optimization (§4)
            cpu::build_lbvh_tree(refs, config, threads, tree, timer);
            cpu::optimize_treelets(tree, config, threads);
            timer.lap("optimize");
            break;
        case Builder::SweepSah:
            cpu::build_sweep_sah_tree(refs, config, threads, tree, timer);
            break;
        case Builder::Sbvh:
            cpu::build_sbvh_tree(mesh, refs, config, threads, tree, timer);
            break;
    }
    out.num_split_references = refs.size();  // SBVH's own references replace the triangles'
    if (config.builder != Builder::Lbvh) {
        cpu::leaf_collapse(tree, refs, out, threads);
        timer.lap("collapse");
    }
    if (valid.num_skipped > 0) {
        const std::int64_t num_refs = static_cast<std::int64_t>(out.prim_ids.size());
#pragma omp parallel for num_threads(threads) schedule(static)
        for (std::int64_t r = 0; r < num_refs; ++r) out.prim_ids[r] = valid.original_index(out.prim_ids[r]);
    }
    // The trace copy is made on the first ray query (Bvh::trace), from the input mesh that prim_ids index.
    out.lazy_trace = cpu::keep_mesh_for_trace(input, threads);
    timer.lap("mesh_copy");
    return out;
}

}  // namespace trbvh
