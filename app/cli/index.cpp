// `graft index --db DIR [--method exact|heat] [--threads N] [--json FILE]`
#include <nlohmann/json.hpp>

#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <set>

#include "app/cli/command.hpp"
#include "app/cli/options.hpp"
#include "core/util/atomic_file.hpp"
#include "core/util/json_fields.hpp"
#include "core/util/error.hpp"
#include "core/util/text.hpp"

namespace graft::cli::index_command {
namespace {

struct Args {
  std::string db;
  std::string json;
  IndexingFlags flags;
};

// What the JSON report says of one mesh (the mesh and its descriptor are not kept).
nlohmann::json index_mesh_json(const semantic::DatabaseEntry& e) {
  // File names and messages may hold any bytes (a file name, a quoted line of a broken file);
  // JSON strings must be UTF-8, so they are escaped.
  nlohmann::json m{{"mesh", escape_text(e.path.string())}};
  if (!e.error.empty()) {
    m["error"] = escape_text(e.error);
    return m;
  }
  m["vertex_count"] = e.mesh->num_vertices();
  m["face_count"] = e.mesh->num_faces();
  m["labeled"] = e.labeled();
  m["labels"] = e.labeled() ? e.descriptor->labels : std::vector<std::string>{};
  m["timings_ms"] = {{"load", e.load_ms}, {"descriptor", e.descriptor_ms}};
  m["from_cache"] = e.from_cache;
  if (!e.warnings.empty()) {
    std::vector<std::string> warnings;
    for (const auto& w : e.warnings) warnings.push_back(escape_text(w));
    m["warnings"] = warnings;
  }
  return m;
}

void index_warn(const semantic::DatabaseEntry& e) {
  // Escaped: a message may quote bytes of a broken file, and each warning must stay one line.
  if (!e.error.empty()) {
    std::cerr << "warning: skipped " << escape_text(e.error) << "\n";
  } else if (!e.labeled()) {
    std::cerr << "warning: " << escape_text(e.path.string())
              << " has no labels: listed as unlabeled, skipped by queries\n";
  }
}

// The database is indexed a batch of meshes at a time, each mesh's descriptor computed or read
// from the cache and only its summary kept: the peak memory is a batch's meshes and descriptors,
// not the database's (a whole 10M-vertex database held 4.4 GB). The store update after it loads
// what it needs a batch at a time too, taking the descriptors from the cache just written.
int run(const Args& a) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto options = database_options(a.flags, "index");
  std::vector<std::string> skipped_raw;
  const std::vector<std::filesystem::path> files = semantic::Database::scan(a.db, &skipped_raw);
  if (files.empty()) throw InputError(a.db + ": no mesh files (.off .obj .ply .stl) in this folder");
  for (const auto& why : skipped_raw) std::cerr << "warning: skipped " << escape_text(why) << "\n";
  std::unique_ptr<tbb::global_control> limit;
  if (options.threads > 0)
    limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                  static_cast<std::size_t>(options.threads));
  const std::size_t batch =
      std::max<std::size_t>(16, 4 * static_cast<std::size_t>(tbb::this_task_arena::max_concurrency()));
  nlohmann::json meshes = nlohmann::json::array();
  std::set<std::string> space;
  int broken = 0, labeled = 0;
  std::size_t done = 0;
  for (std::size_t from = 0; from < files.size(); from += batch) {
    std::vector<semantic::DatabaseEntry> entries(std::min(batch, files.size() - from));
    tbb::parallel_for(std::size_t{0}, entries.size(),
                      [&](std::size_t i) { entries[i] = semantic::Database::load_entry(files[from + i], options); });
    for (const auto& e : entries) {
      meshes.push_back(index_mesh_json(e));
      index_warn(e);
      if (!e.error.empty()) ++broken;
      if (e.labeled()) {
        ++labeled;
        for (const auto& n : e.descriptor->labels) space.insert(label_key(n));
      }
      if (options.progress) options.progress(++done, files.size(), e.path.filename().string());
    }
  }
  const double total_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  // The store (docs/STORE.md) is what `graft query` and the window open; it lives with the cache.
  nlohmann::json store_json;
  if (options.use_cache) {
    const auto t1 = std::chrono::steady_clock::now();
    semantic::StoreOptions so;
    so.database = options;
    so.database.progress = nullptr;
    semantic::StoreReport report;
    const auto store = semantic::Store::update(a.db, so, &report);
    store_json = {
        {"folder", escape_text(store.folder().string())},
        {"bytes", store.mapped_bytes()},
        {"kept", report.kept},
        {"written", report.indexed.size()},
        {"rejected", report.rejected},
        {"timings_ms",
         {{"update", std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count()}}}};
  }
  std::vector<std::string> skipped;
  for (const auto& why : skipped_raw) skipped.push_back(escape_text(why));
  const int count = static_cast<int>(files.size());
  nlohmann::json out{{"db", escape_text(a.db)},
                     {"method", a.flags.method},
                     {"label_space", std::vector<std::string>(space.begin(), space.end())},
                     {"meshes", meshes},
                     {"labeled", labeled},
                     {"unlabeled", count - labeled - broken},
                     {"broken", broken},
                     {"skipped", skipped},
                     {"timings_ms", {{"total", total_ms}}}};
  if (!store_json.is_null()) out["store"] = store_json;
  // Label names are checked to be UTF-8 when read; `replace` is the net for anything else.
  if (!a.json.empty()) write_text_atomically(a.json, json_fields::dump(out, 2));
  std::printf("indexed %d meshes (%d labeled, %d broken) with %zu labels in %.0f ms\n", count, labeled, broken,
              space.size(), total_ms);
  return 0;
}

const Registration reg{"index", "computes and caches every descriptor of a database", [](CLI::App& cmd) {
                         auto a = std::make_shared<Args>();
                         cmd.add_option("--db", a->db, "database folder (scanned recursively)")->required();
                         cmd.add_option("--json", a->json, "write per-mesh vertex counts, labels and timings");
                         add_indexing_flags(cmd, a->flags);
                         return [a] { return run(*a); };
                       }};

}  // namespace
}  // namespace graft::cli::index_command
