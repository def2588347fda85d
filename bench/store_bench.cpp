// The database store (docs/STORE.md) on a generated database: indexing into the store, opening
// it warm, and the query over it (pruned) beside the full scan and the in-memory path it replaces.
// GRAFT_BENCH_STORE_DB names an existing generated folder (the 1,000 creatures per family:
// `graft generate --count 1000 --seed 7`, indexed with `graft index --method heat`); otherwise a
// database of GRAFT_BENCH_STORE_COUNT creatures per family (default 10) is generated and indexed
// into a fresh cache.
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <memory>

#include "bench/bench.hpp"
#include "core/mesh/io.hpp"
#include "core/mesh/topology.hpp"
#include "core/select/brush.hpp"
#include "core/select/ellipsoid.hpp"
#include "core/select/query.hpp"
#include "core/semantic/store.hpp"
#include "core/synth/database.hpp"

namespace graft::bench::store_bench {
namespace {

namespace fs = std::filesystem;

// A disk on the first face of the "hand" label, 8 mean edges wide: the painted hand.
std::vector<int> hand_disk(const Mesh& mesh) {
  const int l = mesh.labels().find("hand");
  int face = 0;
  for (int f = 0; l >= 0 && f < mesh.num_faces(); ++f) {
    if (mesh.face_label(f) == l) {
      face = f;
      break;
    }
  }
  select::SurfacePoint p;
  p.face = face;
  return select::brush_disk(mesh, p, 8.0 * mean_edge_length(mesh));
}

const Registration store_case{
    "store", [](const Context& ctx) {
      std::vector<Row> rows;
      semantic::StoreOptions opt;
      opt.database.method = geodesic::Method::Heat;
      fs::path dir;
      const char* given = std::getenv("GRAFT_BENCH_STORE_DB");
      const bool generated = !(given && *given);
      if (generated) {
        const char* count = std::getenv("GRAFT_BENCH_STORE_COUNT");
        const fs::path base = fs::temp_directory_path() / ("graft-bench-store-" + std::to_string(::getpid()));
        dir = base / "db";
        synth::DatabaseOptions g;
        g.seed = 7;
        g.count = count && *count ? std::atoi(count) : 10;
        synth::generate_database(dir, g);
        opt.database.cache_dir = base / "cache";
      } else {
        dir = given;
      }
      // Indexing: from nothing (generated) or an update with nothing to do (a given, indexed folder).
      semantic::StoreReport report;
      const Timing indexing = measure(1, [&] {
        if (generated) fs::remove_all(opt.database.cache_dir);
        semantic::Store::update(dir, opt, &report);
      });
      semantic::Store store = semantic::Store::update(dir, opt);
      const nlohmann::json sizes{{"meshes", store.entries().size()},
                                 {"labeled", store.num_labeled()},
                                 {"db_vertices", store.total_labeled_vertices()},
                                 {"labels", store.label_space().size()},
                                 {"store_bytes", store.mapped_bytes()}};
      {
        Row r;
        r.name = generated ? "store/index/heat/cold" : "store/update/nothing-changed";
        r.sizes = sizes;
        r.median_ms = indexing.wall_ms;
        r.extra = {{"cpu_ms", indexing.cpu_ms}, {"indexed", report.indexed.size()}};
        rows.push_back(r);
      }
      {
        Row r;
        r.name = "store/open/warm";
        r.sizes = sizes;
        const Timing t = measure(ctx.repeats, [&] { (void)semantic::Store::open(dir, opt); });
        r.median_ms = t.wall_ms;
        r.target_ms = 3000.0;
        r.extra = {{"cpu_ms", t.cpu_ms}};
        rows.push_back(r);
      }
      // The query: a disk on the hand of the first biped, as `graft query` runs it.
      int source = -1;
      for (int i = 0; i < static_cast<int>(store.entries().size()) && source < 0; ++i) {
        const auto* m = store.entries()[i].mesh;
        if (m && m->labeled() && store.entries()[i].path.filename().string().rfind("biped", 0) == 0) source = i;
      }
      if (source < 0) return rows;
      const Mesh mesh = load_mesh(store.entries()[source].path);
      const auto descriptor = semantic::cached_descriptor(mesh, opt.database);
      const select::StoreIndex index(store);
      const Eigen::MatrixXd aligned =
          semantic::aligned_descriptor(*descriptor, index.label_space(), semantic::kDefaultNormalization);
      // The disk with both extents, and the whole hand label painted (each mesh answers with its
      // own part of the labels: Painted::whole_labels).
      const std::vector<int> disk = hand_disk(mesh);
      const int hand = mesh.labels().find("hand");
      const std::vector<int> whole = hand >= 0 ? mesh.label_vertices(hand) : std::vector<int>{};
      struct QueryCase {
        const char* name;
        const std::vector<int>* selection;
        select::Extent extent;
        bool placement;  // the placement prior (the default) or not
      };
      const QueryCase cases[] = {{"share", &disk, select::Extent::Share, true},
                                 {"share-no-placement", &disk, select::Extent::Share, false},
                                 {"ellipsoid", &disk, select::Extent::Ellipsoid, true},
                                 {"whole-label", &whole, select::Extent::Share, true}};
      for (const QueryCase& c : cases) {
        const std::vector<int>& sel = *c.selection;
        if (sel.empty()) continue;
        const select::Ellipsoid e = select::fit_ellipsoid(mesh, aligned, sel);
        select::AnswerOptions pruned;
        pruned.extent = c.extent;
        if (!c.placement) pruned.placement_weight = 0.0;
        const select::Painted painted = select::painted_region(mesh, aligned, sel, pruned.placement_weight > 0.0);
        select::AnswerOptions full = pruned;
        full.prune = false;
        std::size_t found = 0;
        std::vector<select::MeshResult> answer, scanned;
        const Timing t = measure(ctx.repeats, [&] {
          found = 0;
          answer = index.query(e, painted, pruned);
          for (const auto& r : answer) found += r.selected.size();
        });
        const Timing f = measure(ctx.repeats, [&] { scanned = index.query(e, painted, full); });
        // The pruned answer is the full scan's (the tests check it on the small databases; this is
        // the big one's check).
        bool same = answer.size() == scanned.size();
        for (std::size_t i = 0; same && i < answer.size(); ++i) {
          same = answer[i].selected == scanned[i].selected && answer[i].regions.size() == scanned[i].regions.size();
          for (std::size_t k = 0; same && k < answer[i].regions.size(); ++k) {
            const auto& a = answer[i].regions[k];
            const auto& b = scanned[i].regions[k];
            same = a.vertices == b.vertices && a.area == b.area && a.mean_q == b.mean_q;
          }
        }
        Row r;
        r.name = std::string("store/query/") + c.name + "+regions";
        r.sizes = sizes;
        r.sizes["selection"] = sel.size();
        r.median_ms = t.wall_ms;
        r.target_ms = 20.0;
        r.extra = {{"cpu_ms", t.cpu_ms},
                   {"full_scan_ms", f.wall_ms},
                   {"retrieved", found},
                   {"same_as_full_scan", same},
                   {"placement_weight", pruned.placement_weight},
                   {"whole_labels", painted.whole_labels}};
        rows.push_back(r);
      }
      if (generated) {
        // What the store replaces: every mesh and cache file loaded, the in-memory index built.
        Row r;
        r.name = "store/before/database-open+index";
        r.sizes = sizes;
        semantic::DatabaseOptions d = opt.database;
        const Timing t = measure(1, [&] {
          const auto db = semantic::Database::open(dir, d);
          const select::QueryIndex q(db);
        });
        r.median_ms = t.wall_ms;
        r.extra = {{"cpu_ms", t.cpu_ms}};
        rows.push_back(r);
        std::error_code ec;
        fs::remove_all(dir.parent_path(), ec);
      }
      return rows;
    }};

}  // namespace
}  // namespace graft::bench::store_bench
