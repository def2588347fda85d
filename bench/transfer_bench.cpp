// Geometry transfer timings (METHOD §7: paper 17.9 ms alignment and 6.36 s stitching; Graft's
// targets 5 ms and 300 ms) on PSB sizes: heads and hands between humans, the four legs of a
// four-legged animal, an armadillo's hands (the largest PSB meshes).
#include <filesystem>

#include "bench/bench.hpp"
#include "core/mesh/io.hpp"
#include "core/select/query.hpp"
#include "core/transfer/swap.hpp"

namespace graft::bench::transfer_bench {
namespace {

// The swap's stages timed in order on the same pair, each row beside the stage it is part of.
// NOLINTNEXTLINE(readability-function-size): see above.
std::vector<Row> run(const Context& ctx) {
  if (ctx.shared_dir.empty()) return {};
  const std::filesystem::path psb = std::filesystem::path(ctx.shared_dir) / "data" / "psb";
  struct Case {
    const char* name;
    const char* input;
    const char* target;
    const char* label;
  };
  const Case cases[] = {{"human-head", "Human/17.off", "Human/19.off", "head"},
                        {"human-hands", "Human/17.off", "Human/5.off", "hand"},
                        {"fourleg-legs", "FourLeg/381.off", "FourLeg/383.off", "leg"},
                        {"armadillo-hands", "Armadillo/281.off", "Armadillo/283.off", "hand"}};
  std::vector<Row> rows;
  for (const auto& c : cases) {
    if (!std::filesystem::exists(psb / c.input) || !std::filesystem::exists(psb / c.target)) continue;
    auto input = std::make_shared<Mesh>(load_mesh(psb / c.input));
    auto target = std::make_shared<Mesh>(load_mesh(psb / c.target));
    semantic::DatabaseOptions o;
    o.method = geodesic::Method::Heat;
    semantic::Database db;
    db.add(input, o);
    db.add(target, o);
    const select::QueryIndex index(db);
    const auto selection = input->label_vertices(input->labels().find(c.label));
    const auto region = target->label_vertices(target->labels().find(c.label));
    const transfer::SwapOptions options;
    const transfer::Features fin = transfer::compute_features(*input, index.descriptor(0));
    const transfer::Features ftg = transfer::compute_features(*target, index.descriptor(1));

    // Alignment: cut, patches (split where the region has fewer pieces than holes), pairing, ring
    // choice, the whole-region fit and the rim ICP for every component, as a swap runs them. The
    // cut and the patches are index arrays over the two meshes: the kept part is never built as a
    // mesh, and each patch's OpenMesh sub-mesh is built by fuse (timed in the fuse row).
    transfer::Cut cut;
    transfer::AlignedParts aligned;
    auto align = [&] {
      cut = transfer::cut_selection(*input, selection);
      aligned = transfer::align_parts(cut, fin, *target, ftg, region, options);
    };
    const Timing align_t = measure(ctx.repeats, align);
    const Timing cut_t = measure(ctx.repeats, [&] { (void)transfer::cut_selection(*input, selection); });
    const Timing patch_t = measure(ctx.repeats, [&] {
      (void)transfer::extract_patches(*target, transfer::grow_region(*target, region, options.overlap));
    });
    // Ring choice, whole-region fit and rim ICP alone, the step the paper's 17.9 ms stands for.
    std::vector<transfer::Part>& parts = aligned.parts;
    const Timing icp_t = measure(ctx.repeats, [&] {
      for (auto& p : parts) p.alignment = transfer::align_patch(fin, cut, p.hole, ftg, *p.patch, options.align);
    });
    transfer::Fused fused;
    const Timing fuse_t = measure(ctx.repeats, [&] { fused = transfer::fuse(cut, fin, ftg, parts, options.fuse); });
    double gap = 0.0;
    for (const auto& s : fused.seams) gap = std::max(gap, s.max_gap);
    nlohmann::json sizes{{"input_vertices", input->num_vertices()},
                         {"target_vertices", target->num_vertices()},
                         {"selection", selection.size()},
                         {"holes", cut.holes.size()},
                         {"loop_vertices", cut.holes.empty() ? 0 : cut.holes[0].loop.size()}};
    // The machine is shared: CPU time is the number to read, wall time stands beside it.
    rows.push_back({std::string("transfer/align/") + c.name,
                    sizes,
                    align_t.cpu_ms,
                    5.0,
                    {{"wall_ms", align_t.wall_ms},
                     {"ring_choice_and_icp_cpu_ms", icp_t.cpu_ms},
                     {"ring_choice_and_icp_wall_ms", icp_t.wall_ms},
                     {"cut_cpu_ms", cut_t.cpu_ms},
                     {"cut_wall_ms", cut_t.wall_ms},
                     {"patches_cpu_ms", patch_t.cpu_ms},
                     {"patches_wall_ms", patch_t.wall_ms},
                     {"paper_ms", 17.9},
                     {"note", "patch meshes are built in fuse"}}});
    rows.push_back({std::string("transfer/fuse/") + c.name,
                    sizes,
                    fuse_t.cpu_ms,
                    300.0,
                    {{"wall_ms", fuse_t.wall_ms},
                     {"note", "includes building the patch meshes"},
                     {"max_gap", gap},
                     {"result_vertices", fused.mesh.num_vertices()},
                     {"seam_rings", fused.seam_rings},
                     {"self_intersections", fused.self_intersections},
                     {"seam_max_dihedral_deg", fused.seam_max_dihedral_deg},
                     {"band_attempts", fused.timings.attempts},
                     {"join_ms", fused.timings.join_ms},
                     {"remesh_ms", fused.timings.remesh_ms},
                     {"intersections_ms", fused.timings.intersections_ms},
                     {"repair_ms", fused.timings.repair_ms},
                     {"finish_ms", fused.timings.finish_ms},
                     {"paper_ms", 6360.0}}});
    // The whole swap as `graft swap` runs it: features, cut, alignment, fusion, and the retries
    // a fused surface that intersects itself gets.
    transfer::SwapReport report;
    const Timing swap_t = measure(ctx.repeats, [&] {
      report =
          transfer::swap_region(*input, index.descriptor(0), selection, *target, index.descriptor(1), region, options)
              .report;
    });
    double direction = 0.0;
    for (const auto& s : report.seams) direction = std::max(direction, s.direction_deg);
    rows.push_back({std::string("transfer/swap/") + c.name,
                    sizes,
                    swap_t.cpu_ms,
                    300.0,
                    {{"wall_ms", swap_t.wall_ms},
                     {"tries", report.tries},
                     {"max_direction_deg", direction},
                     {"made_self_intersections", report.made_self_intersections()}}});
  }
  return rows;
}

const Registration reg{"transfer", run};

}  // namespace
}  // namespace graft::bench::transfer_bench
