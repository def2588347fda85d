// `graft index --db DIR [--method exact|heat] [--threads N] [--json FILE]`
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <iostream>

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

int run(const Args& a) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto options = database_options(a.flags, "index");
  const auto db = semantic::Database::open(a.db, options);
  const double total_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  // The store (docs/STORE.md) is what `graft query` and the window open; it lives with the cache.
  nlohmann::json store_json;
  if (options.use_cache) {
    const auto t1 = std::chrono::steady_clock::now();
    semantic::StoreOptions so;
    so.database = options;
    so.database.progress = nullptr;
    so.loaded = &db;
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
  warn_about_entries(db);
  nlohmann::json meshes = nlohmann::json::array();
  int broken = 0;
  for (const auto& e : db.entries()) {
    // File names and messages may hold any bytes (a file name, a quoted line of a broken file);
    // JSON strings must be UTF-8, so they are escaped.
    nlohmann::json m{{"mesh", escape_text(e.path.string())}};
    if (!e.error.empty()) {
      ++broken;
      m["error"] = escape_text(e.error);
    } else {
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
    }
    meshes.push_back(m);
  }
  std::vector<std::string> skipped;
  for (const auto& why : db.skipped()) skipped.push_back(escape_text(why));
  nlohmann::json out{{"db", escape_text(a.db)},
                     {"method", a.flags.method},
                     {"label_space", db.label_space()},
                     {"meshes", meshes},
                     {"labeled", db.num_labeled()},
                     {"unlabeled", static_cast<int>(db.entries().size()) - db.num_labeled() - broken},
                     {"broken", broken},
                     {"skipped", skipped},
                     {"timings_ms", {{"total", total_ms}}}};
  if (!store_json.is_null()) out["store"] = store_json;
  // Label names are checked to be UTF-8 when read; `replace` is the net for anything else.
  if (!a.json.empty()) write_text_atomically(a.json, json_fields::dump(out, 2));
  std::printf("indexed %zu meshes (%d labeled, %d broken) with %zu labels in %.0f ms\n", db.entries().size(),
              db.num_labeled(), broken, db.label_space().size(), total_ms);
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
