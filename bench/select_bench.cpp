// Selection benchmarks (METHOD §7): the ellipsoid fit with the selection size and label count, the
// database query with the database vertex count, and refit + requery as live painting does it,
// beside the paper's Table 1 (fit 152.4 ms, correspondence 347.7 ms) and Graft's 5 ms targets.
#include <algorithm>
#include <cmath>
#include <memory>
#include <cstdio>
#include <filesystem>

#include "bench/bench.hpp"
#include "core/mesh/topology.hpp"
#include "core/select/brush.hpp"
#include "core/select/query.hpp"

namespace graft::bench::select_bench {
namespace {

namespace fs = std::filesystem;

constexpr double kPaperFitMs = 152.4, kPaperQueryMs = 347.7, kFitTargetMs = 5.0, kQueryTargetMs = 5.0;

// PSB Human with heat descriptors (cached): the meshes the retrieval evaluation runs on.
const semantic::Database* human_db(const Context& ctx) {
  static std::unique_ptr<semantic::Database> db;
  if (!db && !ctx.shared_dir.empty()) {
    const fs::path dir = fs::path(ctx.shared_dir) / "data" / "psb" / "Human";
    if (!fs::is_directory(dir)) return nullptr;
    semantic::DatabaseOptions opt;
    opt.method = geodesic::Method::Heat;
    db = std::make_unique<semantic::Database>(semantic::Database::open(dir, opt));
  }
  return db.get();
}

// The largest labeled mesh of the database: the source of the fits.
int largest_entry(const semantic::Database& db) {
  int best = -1;
  for (int i = 0; i < static_cast<int>(db.entries().size()); ++i) {
    if (!db.entries()[i].labeled()) continue;
    if (best < 0 || db.entries()[i].mesh->num_vertices() > db.entries()[best].mesh->num_vertices()) best = i;
  }
  return best;
}

// A brush disk around the first vertex of the "hand" label (a selection spanning the wrist for
// the larger radii), radius in units of the mean edge length.
std::vector<int> brush(const Mesh& mesh, double edges) {
  const int l = mesh.labels().find("hand");
  int face = 0;
  if (l >= 0) {
    for (int f = 0; f < mesh.num_faces(); ++f) {
      if (mesh.face_label(f) == l) {
        face = f;
        break;
      }
    }
  }
  select::SurfacePoint p;
  p.face = face;
  return select::brush_disk(mesh, p, edges * mean_edge_length(mesh));
}

int fitted_labels(const select::Ellipsoid& e) {
  int n = 0;
  for (int i = 0; i < e.dims(); ++i) n += std::isfinite(e.axes[i]);
  return n;
}

const Registration fit_case{
    "select/fit", [](const Context& ctx) {
      std::vector<Row> rows;
      const semantic::Database* db = human_db(ctx);
      if (!db) return rows;
      const int s = largest_entry(*db);
      const select::QueryIndex index(*db);
      const Mesh& mesh = *db->entries()[s].mesh;
      for (const select::Energy energy : {select::Energy::Balanced, select::Energy::Code}) {
        for (double radius : {4.0, 8.0, 16.0, 32.0}) {
          const std::vector<int> sel = brush(mesh, radius);
          select::FitOptions opt;
          opt.energy = energy;
          select::Ellipsoid e;
          const Timing t =
              measure(ctx.repeats, [&] { e = select::fit_ellipsoid(mesh, index.descriptor(s), sel, opt); });
          Row r;
          r.name = std::string("select/fit/") + select::to_string(energy) + "/brush" + std::to_string(int(radius));
          r.sizes = {{"selection", sel.size()},
                     {"ring", k_ring(mesh, sel, opt.k_ring).size()},
                     {"labels", fitted_labels(e)},
                     {"mesh_vertices", mesh.num_vertices()}};
          r.median_ms = t.wall_ms;
          r.target_ms = kFitTargetMs;
          r.extra = {{"cpu_ms", t.cpu_ms}, {"evaluations", e.evaluations}, {"paper_ms", kPaperFitMs}};
          rows.push_back(r);
        }
      }
      return rows;
    }};

// Query: the Human folder replicated until the database has at least `target` vertices.
const Registration query_case{
    "select/query", [](const Context& ctx) {
      std::vector<Row> rows;
      const semantic::Database* human = human_db(ctx);
      if (!human) return rows;
      const int s = largest_entry(*human);
      const Mesh& mesh = *human->entries()[s].mesh;
      const select::QueryIndex source_index(*human);
      const std::vector<int> sel = brush(mesh, 16.0);
      const select::Ellipsoid e = select::fit_ellipsoid(mesh, source_index.descriptor(s), sel);
      // The default answer: regions of the painted share, ranked with the placement prior.
      const select::AnswerOptions sized;
      const select::Painted painted = select::painted_region(mesh, source_index.descriptor(s), sel, true);
      select::AnswerOptions unplaced;
      unplaced.placement_weight = 0.0;
      const select::AnswerOptions paper{select::Extent::Ellipsoid};
      for (long target : {long{human->total_labeled_vertices()}, 200000L, 1000000L}) {
        semantic::Database db;
        semantic::DatabaseOptions opt;
        opt.method = geodesic::Method::Heat;
        long total = 0;
        while (total < target) {
          for (const auto& entry : human->entries()) {
            if (!entry.labeled() || total >= target) continue;
            db.add(entry.mesh, opt);
            total += entry.mesh->num_vertices();
          }
        }
        const select::QueryIndex index(db);
        std::size_t found = 0, found_paper = 0;
        // CPU time beside the wall: on this shared machine the wall mostly measures the others.
        const Timing share = measure(ctx.repeats, [&] {
          found = 0;
          for (const auto& r : index.query(e, painted, sized)) found += r.selected.size();
        });
        const Timing no_placement = measure(ctx.repeats, [&] { (void)index.query(e, painted, unplaced); });
        const double with = median_ms(ctx.repeats, [&] {
          found_paper = 0;
          for (const auto& r : index.query(e, painted, paper)) found_paper += r.selected.size();
        });
        const double without = median_ms(ctx.repeats, [&] { (void)index.query(e, painted, paper, false); });
        // The row times what `graft query` and the window run: sized answers with their regions (the
        // paper's 347.7 ms includes its regions too). The q < 1 answer of the paper beside it.
        Row r;
        r.name = "select/query/share+regions/db" + std::to_string(total / 1000) + "k";
        r.sizes = {
            {"db_vertices", total}, {"meshes", db.num_labeled()}, {"labels", index.dims()}, {"selection", sel.size()}};
        r.median_ms = share.wall_ms;
        r.target_ms = total <= 250000 ? kQueryTargetMs : 0.0;  // the goal: 5 ms for a database of about 200k vertices
        r.extra = {{"cpu_ms", share.cpu_ms},
                   {"placement_weight", sized.placement_weight},
                   {"no_placement_ms", no_placement.wall_ms},
                   {"no_placement_cpu_ms", no_placement.cpu_ms},
                   {"retrieved", found},
                   {"ellipsoid_retrieved", found_paper},
                   {"ellipsoid+regions_ms", with},
                   {"ellipsoid_no_regions_ms", without},
                   {"paper_ms", kPaperQueryMs}};
        rows.push_back(r);
      }
      return rows;
    }};

// Live painting: refit and requery the Human database after a brush stroke, within a frame.
const Registration frame_case{
    "select/frame", [](const Context& ctx) {
      std::vector<Row> rows;
      const semantic::Database* db = human_db(ctx);
      if (!db) return rows;
      const int s = largest_entry(*db);
      const Mesh& mesh = *db->entries()[s].mesh;
      const select::QueryIndex index(*db);
      const std::vector<int> sel = brush(mesh, 16.0);
      // What the window runs after a stroke: fit, the painted share and placement, the sized query
      // with regions and the placement prior.
      const Timing with = measure(ctx.repeats, [&] {
        const select::Ellipsoid e = select::fit_ellipsoid(mesh, index.descriptor(s), sel);
        (void)index.query(e, select::painted_region(mesh, index.descriptor(s), sel, true), select::AnswerOptions{});
      });
      const Timing without = measure(ctx.repeats, [&] {
        const select::Ellipsoid e = select::fit_ellipsoid(mesh, index.descriptor(s), sel);
        (void)index.query(e, select::painted_region(mesh, index.descriptor(s), sel, true), select::AnswerOptions{},
                          false);
      });
      Row r;
      r.name = "select/frame/refit+share-requery";
      r.sizes = {{"source_vertices", mesh.num_vertices()},
                 {"selection", sel.size()},
                 {"db_vertices", db->total_labeled_vertices()}};
      r.median_ms = with.wall_ms;
      r.target_ms = 16.0;
      r.extra = {
          {"cpu_ms", with.cpu_ms}, {"without_regions_ms", without.wall_ms}, {"without_regions_cpu_ms", without.cpu_ms}};
      rows.push_back(r);
      return rows;
    }};

}  // namespace
}  // namespace graft::bench::select_bench
