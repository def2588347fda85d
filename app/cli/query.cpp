// `graft query --db DIR --mesh MESH [--labels FILE] --selection SEL [--k-ring K] [--json FILE]`
#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <iostream>
#include <optional>

#include "app/cli/command.hpp"
#include "app/cli/options.hpp"
#include "app/cli/query_structural.hpp"
#include "core/mesh/io.hpp"
#include "core/select/query.hpp"
#include "core/select/view_scan.hpp"
#include "core/util/atomic_file.hpp"
#include "core/util/json_fields.hpp"
#include "core/util/error.hpp"

namespace graft::cli::query_command {
namespace {

namespace fs = std::filesystem;

struct Args {
  std::string db, mesh, labels, selection, json;
  int k_ring = 3;
  std::string energy = select::to_string(select::kDefaultEnergy);
  std::string normalization = semantic::to_string(semantic::kDefaultNormalization);
  std::string extent = select::to_string(select::kDefaultExtent);
  double scale = 1.0;
  std::string mode = "semantic";
  std::string function = "geodesic";
  select::AnswerOptions answer;  // the placement prior's flags (the rest are set from the above)
  std::string placement_from;
  IndexingFlags flags;
};

double ms(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// The command in the order its JSON reports it (mesh, index, fit, answers, timings), each step a few
// lines over core/select that adds its fields to the one JSON object.
// NOLINTNEXTLINE(readability-function-size): see above.
int run(const Args& a) {
  if (a.mode == "structural")
    return query_structural::run(a.db, a.mesh, a.selection, a.json, a.function, {!a.flags.no_cache, a.flags.cache_dir});
  LoadOptions lo;
  if (!a.labels.empty()) lo.labels = a.labels;
  auto mesh = std::make_shared<Mesh>(load_mesh(a.mesh, lo));
  if (!mesh->has_labels()) {
    throw InputError(a.mesh +
                     ": the mesh has no labels, so a selection on it has no semantic descriptor "
                     "(give --labels, or label it with `graft label apply`)");
  }
  const std::vector<int> selection = read_selection(a.selection, mesh->num_vertices());
  if (selection.empty()) throw InputError(a.selection + ": the selection is empty");
  if (a.k_ring < 0) throw InputError("--k-ring must be 0 or more");

  const auto options = database_options(a.flags, "index");
  const bool use_store = options.use_cache && a.normalization == semantic::to_string(semantic::kDefaultNormalization);
  select::FitOptions fit;
  fit.k_ring = a.k_ring;
  fit.energy = select::parse_energy(a.energy);
  select::AnswerOptions answer = a.answer;
  answer.extent = select::parse_extent(a.extent);
  answer.scale = a.scale;
  apply_placement_flags(answer, a.placement_from);

  // Two ways to the same answer: the store (mapped, nothing rebuilt; the default normalization)
  // or the database opened in memory (another normalization, or --no-cache).
  std::optional<semantic::Database> db;
  std::optional<semantic::Store> store;
  std::unique_ptr<select::QueryIndex> index;
  std::unique_ptr<select::StoreIndex> store_index;
  std::vector<fs::path> paths;  // per entry
  int source = -1;
  Eigen::MatrixXd source_descriptor;
  const Mesh* source_mesh = mesh.get();
  const auto t_open = std::chrono::steady_clock::now();
  double prepare_ms = 0.0;
  if (use_store) {
    semantic::StoreOptions so;
    so.database = options;
    store = semantic::Store::update(a.db, so);
    warn_about_store_entries(*store);
    if (store->num_labeled() == 0) throw InputError(a.db + ": the database has no labeled mesh");
    store_index = std::make_unique<select::StoreIndex>(*store);
    for (const auto& e : store->entries()) paths.push_back(e.path);
    if (a.labels.empty()) {
      std::error_code ec;
      const fs::path want = fs::weakly_canonical(a.mesh, ec);
      for (std::size_t i = 0; i < paths.size() && source < 0; ++i) {
        if (paths[i].filename() == want.filename() && fs::weakly_canonical(paths[i], ec) == want &&
            store->entries()[i].mesh && store->entries()[i].mesh->labeled()) {
          source = static_cast<int>(i);
        }
      }
    }
    const auto descriptor = semantic::cached_descriptor(*mesh, options);
    if (source < 0) {
      source = store_index->add(*mesh, *descriptor);
      paths.push_back(a.mesh);
    }
    source_descriptor =
        semantic::aligned_descriptor(*descriptor, store_index->label_space(), semantic::kDefaultNormalization);
    // The query's threads set up before the query is timed (docs/STORE.md): started, their
    // scratch sized for the largest mesh, and memory for answers of up to an eighth of the
    // database's vertices (8 bytes a vertex: `selected` and the regions' copy) written once.
    const auto t_prepare = std::chrono::steady_clock::now();
    long largest = mesh->num_vertices(), vertices = mesh->num_vertices();
    for (const auto& e : store->entries()) {
      if (!e.mesh || !e.mesh->labeled()) continue;
      largest = std::max<long>(largest, e.mesh->num_vertices);
      vertices += e.mesh->num_vertices;
    }
    select::view_scan::prepare_threads(largest, static_cast<std::size_t>(vertices / 8) * 8);
    prepare_ms = ms(t_prepare);
  } else {
    db = semantic::Database::open(a.db, options);
    warn_about_entries(*db);
    if (db->num_labeled() == 0) throw InputError(a.db + ": the database has no labeled mesh");
    if (const auto* e = db->find(a.mesh); e && a.labels.empty()) {
      source = static_cast<int>(e - db->entries().data());
    } else {
      db->add(mesh, options);
      source = static_cast<int>(db->entries().size()) - 1;
    }
    index = std::make_unique<select::QueryIndex>(*db, semantic::parse_normalization(a.normalization));
    for (const auto& e : db->entries()) paths.push_back(e.path);
    source_mesh = db->entries()[source].mesh.get();
    source_descriptor = index->descriptor(source);
  }
  const std::vector<std::string> label_space = store_index ? store_index->label_space() : db->label_space();
  const double open_ms = ms(t_open);

  const auto t0 = std::chrono::steady_clock::now();
  const select::Ellipsoid ellipsoid = select::fit_ellipsoid(*source_mesh, source_descriptor, selection, fit);
  const double fit_ms = ms(t0);
  const select::Painted painted =
      select::painted_region(*source_mesh, source_descriptor, selection, answer.placement_weight > 0.0);
  const auto t1 = std::chrono::steady_clock::now();
  const auto results =
      store_index ? store_index->query(ellipsoid, painted, answer) : index->query(ellipsoid, painted, answer);
  const double query_ms = ms(t1);
  const std::function<double(int)> total_area = [&](int entry) {
    return store_index ? store_index->total_area(entry) : index->total_area(entry);
  };

  nlohmann::json center = nlohmann::json::array(), axes = nlohmann::json::array();
  for (int i = 0; i < ellipsoid.dims(); ++i) {
    center.push_back(ellipsoid.center[i]);
    // JSON has no infinity: an unconstrained axis is written as null.
    axes.push_back(std::isfinite(ellipsoid.axes[i]) ? nlohmann::json(ellipsoid.axes[i]) : nlohmann::json());
  }
  nlohmann::json out{
      {"source", a.mesh},
      {"labels", label_space},
      {"ellipsoid",
       {{"center", center}, {"axes", axes}, {"evaluations", ellipsoid.evaluations}, {"energy", ellipsoid.energy}}},
      {"timings_ms", {{"open", open_ms}, {"prepare", prepare_ms}, {"fit", fit_ms}, {"query", query_ms}}},
      {"selection_size", selection.size()},
      {"normalization", a.normalization},
      {"energy", a.energy},
      {"extent", a.extent},
      {"scale", a.scale},
      {"painted_share", painted.share}};
  // Whether the placement prior ranked the answers, and on how many other meshes (a mesh that
  // shares fewer than three labels with the source, or an answer of whole labels, has none).
  int placed = 0;
  for (const auto& r : results) placed += r.entry != source && r.placement ? 1 : 0;
  out["placement"] = {{"weight", answer.placement_weight},
                      {"floor", answer.placement_floor},
                      {"cap", answer.placement_cap},
                      {"from", select::to_string(answer.placement_from)},
                      {"applied", placed > 0},
                      {"meshes", placed}};
  nlohmann::json list = nlohmann::json::array();
  for (const auto& r : results) {
    // The source added for this query is reported under its own path like any other mesh.
    nlohmann::json regions = nlohmann::json::array();
    for (const auto& g : r.regions)
      regions.push_back({{"vertices", g.vertices}, {"area", g.area}, {"mean_q", g.mean_q}});
    list.push_back({{"mesh", paths[static_cast<std::size_t>(r.entry)].string()},
                    {"vertex_count", r.vertex_count},
                    {"selected", r.selected},
                    {"regions", regions},
                    {"is_source", r.entry == source}});
  }
  out["results"] = list;
  // The regions of every other mesh in the order the window lists them (select::rank_hits).
  nlohmann::json ranked = nlohmann::json::array();
  for (const auto& h : select::rank_hits(results, total_area, painted.share, source)) {
    ranked.push_back({{"mesh", paths[static_cast<std::size_t>(h.entry)].string()},
                      {"region", h.region},
                      {"share", h.share},
                      {"mean_q", h.mean_q}});
  }
  out["ranked"] = ranked;
  int without = 0;
  for (const auto& r : results) without += r.entry != source && r.rejected ? 1 : 0;
  out["meshes_without_meaning"] = without;
  const std::string text = json_fields::dump(out, 2);
  if (a.json.empty()) {
    std::cout << text;
  } else {
    write_text_atomically(a.json, text);
    std::size_t found = 0;
    for (const auto& r : results) found += r.regions.size();
    std::cerr << "query: " << found << " regions on " << results.size() << " meshes (fit " << fit_ms << " ms, query "
              << query_ms << " ms)\n";
  }
  // The two ends of what a painting can be, said in words (the answers are in the JSON).
  if (painted.whole_labels && painted.share >= 0.999) {
    std::cerr
        << "query: the selection is the whole mesh; every mesh answers with all of its parts of the same labels\n";
  } else if (selection.size() == 1) {
    std::cerr << "query: the selection is one vertex; each mesh answers with its closest place, sized like that "
                 "vertex's share of its mesh (--scale enlarges it)\n";
  }
  if (without > 0) {
    std::cerr << "query: " << without << " of " << results.size() - 1
              << " other meshes lack every label the selection lies on; nothing retrieved there\n";
  }
  return 0;
}

const Registration reg{
    "query", "fits the ellipsoid to a selection and queries the database", [](CLI::App& cmd) {
      auto a = std::make_shared<Args>();
      cmd.add_option("--db", a->db, "database folder")->required();
      cmd.add_option("--mesh", a->mesh, "the mesh the selection was painted on")->required();
      cmd.add_option("--labels", a->labels, "label file of --mesh (default: found next to it)");
      cmd.add_option("--selection", a->selection, "selection file: one 0-based vertex index per line")->required();
      cmd.add_option("--k-ring", a->k_ring, "rings of negative examples around the selection")->capture_default_str();
      cmd.add_option("--energy", a->energy, "energy of the fit: balanced (default), code or paper")
          ->check(CLI::IsMember({"balanced", "code", "paper"}))
          ->capture_default_str();
      cmd.add_option("--normalization", a->normalization, "descriptor scaling: max, area or none")
          ->check(CLI::IsMember({"max", "area", "none"}))
          ->capture_default_str();
      cmd.add_option("--extent", a->extent,
                     "answer size: share (each region the painted share of its mesh) or "
                     "ellipsoid (every vertex with q < 1, the paper's)")
          ->check(CLI::IsMember({"share", "ellipsoid"}))
          ->capture_default_str();
      cmd.add_option("--scale", a->scale, "share: region size times the painted share (below 1 precise, above 1 loose)")
          ->check(CLI::PositiveNumber)
          ->capture_default_str();
      add_placement_flags(cmd, a->answer, a->placement_from);
      cmd.add_option("--json", a->json, "write the result here (default: stdout)");
      cmd.add_option("--mode", a->mode,
                     "semantic (the ellipsoid; needs labels) or structural (Reeb-graph matching; "
                     "labels on neither side)")
          ->check(CLI::IsMember({"semantic", "structural"}))
          ->capture_default_str();
      cmd.add_option("--function", a->function, "structural: geodesic or centroid")
          ->check(CLI::IsMember({"geodesic", "centroid"}))
          ->capture_default_str();
      add_indexing_flags(cmd, a->flags);
      return [a] { return run(*a); };
    }};

}  // namespace
}  // namespace graft::cli::query_command
