// Descriptor benchmarks (issue 2): the whole per-label descriptor of a mesh, exact and heat,
// with the heat method's error against exact beside it.
#include <cmath>
#include <filesystem>

#include "bench/bench.hpp"
#include "core/mesh/io.hpp"
#include "core/semantic/descriptor.hpp"

namespace graft::bench {
namespace {

namespace fs = std::filesystem;

std::vector<Row> descriptor_rows(const std::string& name, const Mesh& mesh, const Context& ctx) {
  using semantic::compute_descriptor;
  std::vector<Row> rows;
  const nlohmann::json sizes{{"vertices", mesh.num_vertices()}, {"faces", mesh.num_faces()},
                             {"labels", mesh.label_names().size()}};
  semantic::Descriptor exact, heat;
  const double exact_ms = median_ms(ctx.repeats, [&] { exact = compute_descriptor(mesh, {geodesic::Method::Exact}); });
  const double heat_ms = median_ms(ctx.repeats, [&] { heat = compute_descriptor(mesh, {geodesic::Method::Heat}); });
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
  Row re{"descriptor/exact/" + name, sizes, exact_ms, 1500.0, {}};
  Row rh{"descriptor/heat/" + name, sizes, heat_ms, 150.0,
         {{"mean_error_vs_exact", n ? sum / n / largest : 0.0}, {"max_error_vs_exact", largest > 0 ? worst / largest : 0.0},
          {"error_unit", "largest exact distance"}}};
  rows.push_back(re);
  rows.push_back(rh);
  return rows;
}

const Registration reg{"descriptor", [](const Context& ctx) {
                         std::vector<Row> rows;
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
}  // namespace graft::bench
