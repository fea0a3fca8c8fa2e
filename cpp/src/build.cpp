// The CPU build pipeline (paper Fig. 3): references ─▶ intermediate tree by the chosen builder ─▶
// leaf collapse (§3.1) ─▶ final BVH.
#include "trbvh/build.hpp"

#include "cpu/lbvh_builder.hpp"
#include "cpu/leaf_collapse.hpp"
#include "cpu/parallel.hpp"
#include "cpu/presplit.hpp"
#include "cpu/trace_copy.hpp"
#include "cpu/treelet_optimization.hpp"
#include "cpu/triangle_references.hpp"
#include "reference/sbvh_builder.hpp"
#include "reference/sweep_sah_builder.hpp"

namespace trbvh {

Bvh build(const MeshView& mesh, const BuildConfig& config) {
    config.validate();
    validate_mesh(mesh);
    const int threads = cpu::resolve_threads(config.threads);

    Bvh out;
    out.sah = config.sah;
    out.builder = builder_name(config.builder);
    out.num_triangles = mesh.num_faces;
    cpu::StageTimer timer(out.stage_ms);

    cpu::References refs = cpu::triangle_references(mesh, threads);
    timer.lap("references");
    if (config.split_budget > 0) {  // §5; validate() admits it only for the builders that take it
        refs = cpu::presplit(mesh, refs, config.split_budget, threads);
        timer.lap("presplit");
    }
    cpu::BinaryTree tree;
    switch (config.builder) {
        case Builder::Lbvh:
            cpu::build_lbvh_tree(refs, config, threads, tree, timer);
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
    cpu::leaf_collapse(tree, refs, config.sah, out, threads);
    timer.lap("collapse");
    out.trace = cpu::make_trace_copy(out, mesh, threads);
    timer.lap("trace_copy");
    return out;
}

}  // namespace trbvh
