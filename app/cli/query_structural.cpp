#include "app/cli/query_structural.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iostream>

#include "core/mesh/io.hpp"
#include "core/mesh/topology.hpp"
#include "core/semantic/database.hpp"
#include "core/structure/match.hpp"
#include "core/structure/query.hpp"
#include "core/util/atomic_file.hpp"
#include "core/util/error.hpp"
#include "core/util/json_fields.hpp"
#include "core/util/text.hpp"
#include "core/util/timing.hpp"

namespace graft::cli::query_structural {

namespace fs = std::filesystem;

int run(const std::string& db, const std::string& mesh_path, const std::string& selection_path, const std::string& json,
        const std::string& function, const structure::GraphCacheUse& cache) {
  if (!fs::is_directory(db)) throw InputError(db + ": not a folder");
  LoadOptions no_labels;
  no_labels.load_labels = false;
  const Mesh source = load_mesh(mesh_path, no_labels);
  const std::vector<int> selection = read_selection(selection_path, source.num_vertices());
  if (selection.empty()) throw InputError(selection_path + ": the selection is empty");
  structure::ReebOptions options;
  options.function = structure::parse_function(function);
  auto t0 = std::chrono::steady_clock::now();
  const structure::ReebGraph gs = structure::cached_reeb_graph(source, options, cache);
  const double reeb_source_ms = ms_since(t0);
  const std::vector<int> painted = structure::painted_nodes(source, gs, selection);
  const std::vector<Vec3> placement = structure::node_placement(source, gs);

  // The database's own walk: what it leaves out (a FIFO, an unreadable folder) is said.
  std::vector<std::string> skipped;
  const std::vector<fs::path> files = semantic::Database::scan(db, &skipped);
  for (const auto& why : skipped) std::cerr << "warning: skipped " << escape_text(why) << "\n";
  const fs::path source_abs = fs::weakly_canonical(mesh_path);
  double reeb_ms = 0, match_ms = 0;
  nlohmann::json results = nlohmann::json::array();
  for (const fs::path& p : files) {
    Mesh target;
    try {
      target = load_mesh(p, no_labels);
    } catch (const InputError& e) {
      std::cerr << "warning: " << e.what() << " (skipped)\n";
      continue;
    }
    t0 = std::chrono::steady_clock::now();
    const structure::ReebGraph gt = structure::cached_reeb_graph(target, options, cache);
    reeb_ms += ms_since(t0);
    const structure::StructuralAnswer a = structure::answer_on(gs, placement, painted, target, gt);
    match_ms += a.match_ms;
    nlohmann::json nodes = nlohmann::json::array();
    for (const auto& [v, t] : a.nodes) nodes.push_back({{"source_node", v}, {"target_node", t}});
    const std::vector<int>& vertices = a.selected;
    nlohmann::json regions = nlohmann::json::array();
    for (const auto& r : a.regions) regions.push_back({{"vertices", r.vertices}, {"area", r.area}});
    results.push_back({{"mesh", p.string()},
                       {"vertex_count", target.num_vertices()},
                       {"selected", vertices},
                       {"regions", regions},
                       {"nodes", nodes},
                       {"cost", a.cost},
                       {"is_source", fs::weakly_canonical(p) == source_abs}});
  }
  nlohmann::json out{{"source", mesh_path},
                     {"mode", "structural"},
                     {"function", function},
                     {"selection_size", selection.size()},
                     {"painted_nodes", painted},
                     {"timings_ms", {{"reeb_source", reeb_source_ms}, {"reeb_database", reeb_ms}, {"match", match_ms}}},
                     {"results", results}};
  const std::string text = json_fields::dump(out, 2);
  if (json.empty()) {
    std::cout << text;
  } else {
    write_text_atomically(json, text);
    std::cerr << "query: structural, " << painted.size() << " painted nodes matched on " << results.size()
              << " meshes\n";
  }
  return 0;
}

}  // namespace graft::cli::query_structural
