// Descriptor benchmarks (docs/DESCRIPTOR.md): the whole per-label descriptor of a mesh, exact and heat,
// with the heat method's error against exact beside it.
#include <cmath>
#include <filesystem>

#include "app/cli/command.hpp"
#include "bench/bench.hpp"
#include "core/mesh/io.hpp"
#include "core/semantic/descriptor.hpp"

namespace graft::bench::descriptor_bench {
namespace {

namespace fs = std::filesystem;

std::vector<Row> descriptor_rows(const std::string& name, const Mesh& mesh, const Context& ctx) {
  using semantic::compute_descriptor;
  std::vector<Row> rows;
  const nlohmann::json sizes{
      {"vertices", mesh.num_vertices()}, {"faces", mesh.num_faces()}, {"labels", mesh.label_names().size()}};
  semantic::Descriptor exact, heat;
  const Timing exact_t = measure(ctx.repeats, [&] { exact = compute_descriptor(mesh, {geodesic::Method::Exact}); });
  const Timing heat_t = measure(ctx.repeats, [&] { heat = compute_descriptor(mesh, {geodesic::Method::Heat}); });
  double largest = 0, sum = 0, worst = 0;
  long n = 0;
  for (int l = 0; l < exact.num_labels(); ++l) {
    for (int v = 0; v < exact.num_vertices(); ++v) {
      const double e = exact.distance(v, l);
      if (!std::isfinite(e)) continue;
      largest = std::max(largest, e);
      const double err = std::abs(heat.distance(v, l) - e);
      sum += err;
      worst = std::max(worst, err);
      ++n;
    }
  }
  Row re{"descriptor/exact/" + name, sizes, exact_t.wall_ms, 1500.0, {{"cpu_ms", exact_t.cpu_ms}}};
  Row rh{"descriptor/heat/" + name,
         sizes,
         heat_t.wall_ms,
         150.0,
         {{"cpu_ms", heat_t.cpu_ms},
          {"mean_error_vs_exact", n ? sum / n / largest : 0.0},
          {"max_error_vs_exact", largest > 0 ? worst / largest : 0.0},
          {"error_unit", "largest exact distance"}}};
  rows.push_back(re);
  rows.push_back(rh);
  return rows;
}

const Registration reg{"descriptor", [](const Context& ctx) {
                         std::vector<Row> rows;
                         // A generated creature of the default database (always there after a build).
                         const fs::path gen = fs::path(cli::default_database_dir()) / "biped" / "biped_00_hi.off";
                         if (fs::exists(gen)) {
                           for (auto& r : descriptor_rows("generated-biped-00-hi", load_mesh(gen), ctx))
                             rows.push_back(r);
                         }
                         if (ctx.shared_dir.empty()) return rows;
                         const fs::path human = fs::path(ctx.shared_dir) / "data" / "psb" / "Human" / "19.off";
                         if (fs::exists(human)) {
                           for (auto& r : descriptor_rows("psb-human-19", load_mesh(human), ctx)) rows.push_back(r);
                         }
                         const fs::path four = fs::path(ctx.shared_dir) / "data" / "psb" / "FourLeg" / "381.off";
                         if (fs::exists(four)) {
                           for (auto& r : descriptor_rows("psb-fourleg-381", load_mesh(four), ctx)) rows.push_back(r);
                         }
                         return rows;
                       }};

}  // namespace
}  // namespace graft::bench::descriptor_bench
