// `graft swap --mesh MESH [--labels FILE] --selection SEL --target MESH2 [--target-labels FILE]
//  [--region SEL2] [--db DIR] [--elasticity E] [--iterations N] [--overlap S] [--twist DEG] [--tilt DEG]
//  [--scale S] --out FILE [--json FILE]`
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>

#include "app/cli/command.hpp"
#include "app/cli/options.hpp"
#include "core/mesh/io.hpp"
#include "core/select/query.hpp"
#include "core/transfer/swap.hpp"
#include "core/util/atomic_file.hpp"
#include "core/util/json_fields.hpp"
#include "core/util/error.hpp"

namespace graft::cli::swap_command {
namespace {

struct Args {
  std::string mesh, labels, selection, target, target_labels, region, db, out, json;
  int k_ring = 3;
  bool no_scale = false, no_remesh = false, allow_self_intersections = false, rim_only = false;
  transfer::SwapOptions swap;
  IndexingFlags flags;
};

std::shared_ptr<Mesh> load_labeled(const std::string& path, const std::string& labels, const char* flag) {
  LoadOptions lo;
  if (!labels.empty()) lo.labels = labels;
  auto mesh = std::make_shared<Mesh>(load_mesh(path, lo));
  if (!mesh->has_labels()) {
    throw InputError(path + ": the mesh has no labels, so it has no semantic descriptor (give " + flag +
                     ", or label it with `graft label apply`)");
  }
  return mesh;
}

// The entry of `path` in the database, or a new one for `mesh` (explicit labels always add).
int entry_of(semantic::Database& db, const std::shared_ptr<Mesh>& mesh, const std::string& path, bool explicit_labels,
             const semantic::DatabaseOptions& options) {
  if (const auto* e = db.find(path); e && !explicit_labels && e->labeled())
    return static_cast<int>(e - db.entries().data());
  db.add(mesh, options);
  return static_cast<int>(db.entries().size()) - 1;
}

// The command in the order its report gives it (inputs, target, swap, checks, files), each step a
// few lines over core/transfer that adds its fields to the one report.
// NOLINTNEXTLINE(readability-function-size): see above.
int run(Args a) {
  if (a.swap.fuse.elasticity < 0 || a.swap.fuse.elasticity > 1) throw InputError("--elasticity must be within [0, 1]");
  if (a.swap.fuse.iterations < 0) throw InputError("--iterations must be 0 or more");
  if (a.swap.overlap < 0) throw InputError("--overlap must be 0 or more");
  auto mesh = load_labeled(a.mesh, a.labels, "--labels");
  auto target = load_labeled(a.target, a.target_labels, "--target-labels");
  const std::vector<int> selection = read_selection(a.selection, mesh->num_vertices());
  if (selection.empty()) throw InputError(a.selection + ": the selection is empty");
  std::vector<int> region;
  if (!a.region.empty()) {
    region = read_selection(a.region, target->num_vertices());
    if (region.empty()) throw InputError(a.region + ": the region is empty");
  }

  const auto options = database_options(a.flags, "index");
  semantic::Database db = a.db.empty() ? semantic::Database() : semantic::Database::open(a.db, options);
  if (!a.db.empty()) warn_about_entries(db);
  const int source = entry_of(db, mesh, a.mesh, !a.labels.empty(), options);
  const int goal = entry_of(db, target, a.target, !a.target_labels.empty(), options);
  const select::QueryIndex index(db);
  const Mesh& in_mesh = *db.entries()[source].mesh;
  const Mesh& tg_mesh = *db.entries()[goal].mesh;

  double fit_ms = 0.0, query_ms = 0.0;
  if (region.empty()) {
    select::FitOptions fit;
    fit.k_ring = a.k_ring;
    region = select::donor_region(index, source, selection, goal, fit, &fit_ms, &query_ms);
    if (region.empty()) {
      throw InputError(a.target + ": the target has none of the labels the selection lies on, so no region matches it");
    }
  }
  if (!(a.swap.adjust.scale > 0) || !std::isfinite(a.swap.adjust.scale)) throw InputError("--scale must be above 0");
  if (!std::isfinite(a.swap.adjust.twist_deg) || !std::isfinite(a.swap.adjust.tilt_deg)) {
    throw InputError("--twist and --tilt must be finite numbers of degrees");
  }
  a.swap.align.scale = !a.no_scale;
  a.swap.align.whole_region = !a.rim_only;
  a.swap.fuse.remesh = !a.no_remesh;
  a.swap.fuse.weights = a.swap.align.weights;
  const auto result = transfer::swap_region(in_mesh, index.descriptor(source), selection, tg_mesh,
                                            index.descriptor(goal), region, a.swap);
  const auto check = transfer::check_surface(result.mesh);
  const auto& r = result.report;

  // A surface that intersects itself is not written unless asked for: the report says why.
  // Only what the swap made counts: the inputs' own pairs (touching fingers, elsewhere or in the
  // donor's part) are theirs. Without re-meshing the fusion does not count, so every pair does.
  const int made = r.self_intersections >= 0 ? r.made_self_intersections() : check.self_intersections;
  const bool broken = made > 0 && !a.allow_self_intersections;
  if (!broken) {
    save_mesh_and_labels(result.mesh, a.out);
  }

  double max_direction = 0.0;
  for (const auto& s : r.seams) max_direction = std::max(max_direction, s.direction_deg);
  nlohmann::json seams = nlohmann::json::array();
  for (std::size_t h = 0; h < r.seams.size(); ++h) {
    const auto& s = r.seams[h];
    const auto& al = r.alignments[h];
    seams.push_back({{"hole", s.hole},
                     {"patch", r.patch_of_hole[h]},
                     {"loop_vertices", s.loop_vertices},
                     {"ring", s.ring},
                     {"gap_before", s.gap_before},
                     {"max_gap", s.max_gap},
                     {"band_width", s.band_width},
                     {"bridge_faces", s.bridge_faces},
                     {"icp_iterations", al.iterations},
                     {"icp_rms", al.rms},
                     {"scale", al.transform.scale},
                     {"side", al.side},
                     {"turned", al.turned},
                     {"direction_deg", s.direction_deg},
                     {"from_region", al.from_region},
                     {"turn_deg", al.turn_deg},
                     {"rim_refined", al.rim_refined},
                     {"turned_back", al.turned_back}});
  }
  nlohmann::json out{
      {"out", a.out},
      {"labels_out", psb_labels_path(a.out).string()},
      {"vertices", result.mesh.num_vertices()},
      {"faces", result.mesh.num_faces()},
      {"components", check.components},
      {"boundary_loops", check.boundary_loops},
      {"manifold", check.manifold},
      {"self_intersections", check.self_intersections},
      {"made_self_intersections", made},
      {"holes", r.components},
      {"region_vertices", region.size()},
      {"seam",
       {{"max_gap", r.max_gap},
        {"rings", r.rings},
        {"remeshed_rings", r.seam_rings},
        {"max_dihedral_deg", r.seam_max_dihedral_deg},
        {"mean_dihedral_deg", r.seam_mean_dihedral_deg},
        {"surface_mean_dihedral_deg", r.mean_dihedral_deg},
        {"per_hole", seams}}},
      {"adjustment",
       {{"twist_deg", a.swap.adjust.twist_deg}, {"tilt_deg", a.swap.adjust.tilt_deg}, {"scale", a.swap.adjust.scale}}},
      {"max_direction_deg", max_direction},
      {"attempt", r.attempts},
      {"tries", r.tries},
      {"timings_ms", {{"fit", fit_ms}, {"query", query_ms}, {"align", r.align_ms}, {"fuse", r.fuse_ms}}}};
  if (broken) out["written"] = false;
  const std::string text = json_fields::dump(out, 2);
  if (a.json.empty()) {
    std::cout << text;
  } else {
    write_text_atomically(a.json, text);
  }
  std::cerr << "swap: " << r.components << " hole(s) filled, " << result.mesh.num_vertices() << " vertices, max gap "
            << r.max_gap << ", " << check.self_intersections << " self-intersections (align " << r.align_ms
            << " ms, fuse " << r.fuse_ms << " ms)\n";
  if (broken) {
    throw InputError(
        "the fused surface intersects itself (" + std::to_string(made) +
        " intersecting face pairs made by the swap, after " + std::to_string(r.tries) +
        " tries with other overlaps and patch rings, the re-meshed seam band widened to " +
        std::to_string(r.seam_rings) + " rings); " + a.out +
        " was not written (try another --region or --overlap, or pass --allow-self-intersections to keep it)");
  }
  return 0;
}

const Registration reg{
    "swap", "replaces the selected region of a mesh by the corresponding region of another", [](CLI::App& cmd) {
      auto a = std::make_shared<Args>();
      auto& w = a->swap.align.weights;
      cmd.add_option("--mesh", a->mesh, "the mesh the selection was painted on")->required();
      cmd.add_option("--labels", a->labels, "label file of --mesh (default: found next to it)");
      cmd.add_option("--selection", a->selection, "selection file: one 0-based vertex index per line")->required();
      cmd.add_option("--target", a->target, "the mesh the new part comes from")->required();
      cmd.add_option("--target-labels", a->target_labels, "label file of --target (default: found next to it)");
      cmd.add_option("--region", a->region, "the target's region (vertex file); default: the ellipsoid query");
      cmd.add_option("--db", a->db, "database giving the label space (default: the two meshes)");
      cmd.add_option("--elasticity", a->swap.fuse.elasticity, "soft ICP: support shrink per iteration, 0..1")
          ->capture_default_str();
      cmd.add_option("--iterations", a->swap.fuse.iterations, "soft ICP iterations")->capture_default_str();
      cmd.add_option("--overlap", a->swap.overlap, "target region growth beyond the match, as an area fraction")
          ->capture_default_str();
      cmd.add_option("--out", a->out, "the fused mesh (.off .obj .ply .stl); labels go to <stem>_labels.txt")
          ->required();
      cmd.add_option("--json", a->json, "write the report here (default: stdout)");
      cmd.add_option("--k-ring", a->k_ring, "rings of negative examples for the ellipsoid fit")->capture_default_str();
      cmd.add_option("--position-weight", w.position, "Eq. 8 a1")->capture_default_str();
      cmd.add_option("--normal-weight", w.normal, "Eq. 8 a2")->capture_default_str();
      cmd.add_option("--curvature-weight", w.curvature, "Eq. 8 a3")->capture_default_str();
      cmd.add_option("--semantic-weight", w.semantic, "Eq. 8 a4 (0: the purely geometric variant)")
          ->capture_default_str();
      cmd.add_option("--seam-rings", a->swap.fuse.seam_rings,
                     "rings on each side of the bridge that are re-meshed and faired")
          ->capture_default_str();
      cmd.add_option("--twist", a->swap.adjust.twist_deg, "turn the new part round its rim's normal, degrees")
          ->capture_default_str();
      cmd.add_option("--tilt", a->swap.adjust.tilt_deg, "tilt the new part about its rim's longest axis, degrees")
          ->capture_default_str();
      cmd.add_option("--scale", a->swap.adjust.scale, "scale the new part about its rim's centre")
          ->capture_default_str();
      cmd.add_flag("--rim-only", a->rim_only,
                   "align by the rim alone (Léon et al. 2016, Sec. 6.1), without the whole-region fit");
      cmd.add_flag("--no-scale", a->no_scale, "ICP without scale (the coarse scale still applies)");
      cmd.add_flag("--no-remesh", a->no_remesh, "skip the seam re-meshing and fairing");
      cmd.add_flag("--allow-self-intersections", a->allow_self_intersections,
                   "write the result even if it intersects itself (otherwise: exit 1, nothing written)");
      add_indexing_flags(cmd, a->flags);
      return [a] { return run(*a); };
    }};

}  // namespace
}  // namespace graft::cli::swap_command
