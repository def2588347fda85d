// `graft eval structure --db DIR [--json FILE]`: for every ordered pair (A, B) of meshes of a
// category, A's labels taken from B through the structural matching (A's own labels only score
// the result), as the share of A's area that gets its true label; with and without the
// structural terms St_S and Sz_S, for each function. The meshes of a category, in numeric order,
// split into a first half (dev: parameters are chosen there) and a second half (test: reported).
#include "app/cli/eval_structure.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>

#include "app/cli/structure_options.hpp"
#include "core/mesh/io.hpp"
#include "core/util/atomic_file.hpp"
#include "core/util/json_fields.hpp"
#include "core/util/error.hpp"
#include "core/util/timing.hpp"

namespace graft::cli::eval_structure {
namespace {

namespace fs = std::filesystem;

struct EvalStructureArgs {
  std::string db, json;
  std::vector<std::string> groups;
  std::vector<std::string> functions{"geodesic", "centroid"};
  std::string split = "both";  // dev | test | both
  ReebFlags flags;
  structure::MatchOptions match;
  structure::RefineOptions refine;
};

// Numeric stems sort as numbers (PSB: 1, 3, ..., 19), others by name.
bool eval_structure_stem_less(const fs::path& a, const fs::path& b) {
  const std::string sa = a.stem().string(), sb = b.stem().string();
  const bool na = !sa.empty() && std::all_of(sa.begin(), sa.end(), ::isdigit);
  const bool nb = !sb.empty() && std::all_of(sb.begin(), sb.end(), ::isdigit);
  if (na && nb) return std::stoll(sa) < std::stoll(sb);
  if (na != nb) return na;
  return sa < sb;
}

// The best any matching could score with this decomposition: each patch given the label that
// covers most of its own area.
double eval_structure_bound(const Mesh& mesh, const structure::ReebGraph& g, const Labels& truth) {
  std::vector<std::map<int, double>> share(g.nodes.size());
  const TriMesh& tri = mesh.tri();
  for (int f = 0; f < mesh.num_faces(); ++f)
    share[g.face_node[f]][truth.face[f]] += tri.calc_face_area(TriMesh::FaceHandle(f));
  Labels best = truth;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const auto& m = share[g.face_node[f]];
    best.face[f] =
        std::max_element(m.begin(), m.end(), [](const auto& x, const auto& y) { return x.second < y.second; })->first;
  }
  return structure::labeled_area_share(mesh, best, truth);
}

struct EvalStructureMesh {
  fs::path path;
  Mesh mesh;
  Labels truth;
  std::map<std::string, structure::ReebGraph> graph;  // by function
  std::map<std::string, double> reeb_ms;
};

// The labeled meshes of one category folder in name order, each with its graph per function.
std::vector<EvalStructureMesh> load_eval_structure_meshes(const EvalStructureArgs& a, const fs::path& dir) {
  const std::string category = dir.filename().string();
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.is_regular_file() && is_mesh_file(e.path()) && find_label_file(e.path())) files.push_back(e.path());
  std::sort(files.begin(), files.end(), eval_structure_stem_less);
  if (files.size() < 2) return {};
  std::vector<EvalStructureMesh> meshes;
  for (const auto& p : files) {
    EvalStructureMesh m;
    m.path = p;
    LoadOptions lo;
    lo.require_labels = true;
    m.mesh = load_mesh(p, lo);
    m.truth = m.mesh.labels();
    for (const auto& fn : a.functions) {
      ReebFlags flags = a.flags;
      flags.function = fn;
      const auto t0 = std::chrono::steady_clock::now();
      m.graph[fn] = flags.graph(m.mesh);
      m.reeb_ms[fn] = ms_since(t0);
    }
    std::cerr << "eval structure: " << category << " " << p.filename().string() << " (" << m.mesh.num_vertices()
              << " vertices)\n";
    meshes.push_back(std::move(m));
  }
  return meshes;
}

// The settings a run was made with, beside its scores.
nlohmann::json eval_structure_options(const EvalStructureArgs& a) {
  return {{"bands", a.flags.options.bands},
          {"sources", a.flags.options.geodesic_sources},
          {"min_area", a.flags.options.min_area},
          {"collapse_chains", a.flags.options.collapse_chains},
          {"geometry_weight", a.match.geometry_weight},
          {"function_weight", a.match.function_weight},
          {"structure_weight", a.match.structure_weight},
          {"size_weight", a.match.size_weight},
          {"area_weight", a.match.area_weight},
          {"placement_weight", a.match.placement_weight},
          {"rank_cheapest", a.match.rank_cheapest},
          {"refine_reach", a.refine.reach},
          {"nearest", a.refine.nearest},
          {"cheapest", a.refine.cheapest}};
}

int run_eval_structure(const EvalStructureArgs& a) {
  if (!fs::is_directory(a.db)) throw InputError(a.db + ": not a folder");
  if (a.split != "dev" && a.split != "test" && a.split != "both")
    throw InputError("unknown split '" + a.split + "' (use dev, test or both)");
  for (const auto& f : a.functions) structure::parse_function(f);
  std::vector<fs::path> categories;
  for (const auto& e : fs::directory_iterator(a.db))
    if (e.is_directory()) categories.push_back(e.path());
  std::sort(categories.begin(), categories.end());
  nlohmann::json j;
  j["db"] = a.db;
  j["categories"] = nlohmann::json::array();
  j["pairs"] = nlohmann::json::array();
  std::map<std::string, std::pair<double, int>> overall;  // split/function/structure -> sum, count
  std::printf("%-10s %-5s %-9s %6s %10s %10s %8s %8s\n", "category", "split", "function", "pairs", "structure",
              "geometry", "bound", "nodes");
  for (const fs::path& dir : categories) {
    const std::string category = dir.filename().string();
    if (!a.groups.empty() && std::find(a.groups.begin(), a.groups.end(), category) == a.groups.end()) continue;
    std::vector<EvalStructureMesh> meshes = load_eval_structure_meshes(a, dir);
    if (meshes.size() < 2) continue;
    const std::size_t half = (meshes.size() + 1) / 2;
    for (const std::string split : {"dev", "test"}) {
      if (a.split != "both" && a.split != split) continue;
      const std::size_t lo = split == std::string("dev") ? 0 : half,
                        hi = split == std::string("dev") ? half : meshes.size();
      if (hi - lo < 2) continue;
      for (const auto& fn : a.functions) {
        double sum[2] = {0, 0}, nodes = 0, match_ms = 0, reeb_ms = 0, vertices = 0, bound = 0;
        int pairs = 0;
        for (std::size_t s = lo; s < hi; ++s) {
          reeb_ms += meshes[s].reeb_ms[fn];
          vertices += meshes[s].mesh.num_vertices();
          nodes += meshes[s].graph[fn].nodes.size();
          bound += eval_structure_bound(meshes[s].mesh, meshes[s].graph[fn], meshes[s].truth);
          for (std::size_t t = lo; t < hi; ++t) {
            if (s == t) continue;
            const auto& gs = meshes[s].graph[fn];
            const auto& gt = meshes[t].graph[fn];
            nlohmann::json pj = {{"category", category},
                                 {"split", split},
                                 {"function", fn},
                                 {"source", meshes[s].path.string()},
                                 {"target", meshes[t].path.string()}};
            for (int with = 0; with < 2; ++with) {
              structure::MatchOptions o = a.match;
              o.structure = with == 1;
              const auto m = structure::match_graphs(gs, gt, o, structure::node_placement(meshes[s].mesh, gs),
                                                     structure::node_placement(meshes[t].mesh, gt));
              const Labels out = structure::transfer_labels(gs, meshes[s].mesh, gt, meshes[t].mesh, m, a.refine);
              const double acc = structure::labeled_area_share(meshes[s].mesh, out, meshes[s].truth);
              sum[with] += acc;
              if (with) match_ms += m.ms;
              pj[with ? "accuracy" : "accuracy_geometry_only"] = acc;
              pj[with ? "matched" : "matched_geometry_only"] = m.pairs.size();
            }
            j["pairs"].push_back(pj);
            ++pairs;
          }
        }
        const int n = static_cast<int>(hi - lo);
        const double acc = sum[1] / pairs, geo = sum[0] / pairs;
        j["categories"].push_back({{"category", category},
                                   {"split", split},
                                   {"function", fn},
                                   {"meshes", n},
                                   {"pairs", pairs},
                                   {"accuracy", acc},
                                   {"accuracy_geometry_only", geo},
                                   {"decomposition_bound", bound / n},
                                   {"mean_nodes", nodes / n},
                                   {"mean_vertices", vertices / n},
                                   {"mean_reeb_ms", reeb_ms / n},
                                   {"mean_match_ms", match_ms / pairs}});
        std::printf("%-10s %-5s %-9s %6d %10.3f %10.3f %8.3f %8.1f\n", category.c_str(), split.c_str(), fn.c_str(),
                    pairs, acc, geo, bound / n, nodes / n);
        for (int with = 0; with < 2; ++with) {
          auto& o = overall[split + "/" + fn + (with ? "/structure" : "/geometry_only")];
          o.first += with ? acc : geo;
          o.second += 1;
        }
      }
    }
  }
  if (j["categories"].empty()) throw InputError(a.db + ": no category with two labeled meshes");
  j["means"] = nlohmann::json::object();
  for (const auto& [key, v] : overall) {
    j["means"][key] = v.first / v.second;
    std::printf("mean %-32s %.3f\n", key.c_str(), v.first / v.second);
  }
  j["options"] = eval_structure_options(a);
  if (!a.json.empty()) write_text_atomically(a.json, json_fields::dump(j, 1));
  return 0;
}

}  // namespace

std::function<int()> add_subcommand(CLI::App& eval, CLI::App*& sub) {
  auto a = std::make_shared<EvalStructureArgs>();
  sub = eval.add_subcommand("structure",
                            "label transfer through the structural matching, per category, with and "
                            "without the structural terms");
  sub->add_option("--db", a->db, "labeled meshes; categories are its sub-folders")->required();
  sub->add_option("--json", a->json, "write every pair's score here");
  sub->add_option("--category", a->groups, "only these categories (sub-folder names)");
  sub->add_option("--functions", a->functions, "functions to compare (geodesic, centroid)")->capture_default_str();
  sub->add_option("--split", a->split, "dev (first half of each category), test (second half) or both")
      ->capture_default_str();
  add_reeb_flags(*sub, a->flags);
  add_match_flags(*sub, a->match);
  add_refine_flags(*sub, a->refine);
  return [a] { return run_eval_structure(*a); };
}

}  // namespace graft::cli::eval_structure
