// Geodesic distances: our exact window propagation, CGAL's exact solver (reference, one run) and
// the heat method, per label and for a whole descriptor (one multi-source solve per label, the
// labels in parallel with oneTBB), on a generated sphere and on PSB Humans.
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <ctime>
#include <functional>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "bench/bench.hpp"
#include "core/geodesic/geodesic.hpp"
#include "core/mesh/io.hpp"

namespace graft::bench::geodesic_bench {
namespace {

struct LabeledInput {
  std::string name;
  Surface surface;
  std::vector<std::string> labels;
  std::vector<std::vector<int>> sources;  // per label: the vertices of its faces
};

// A PSB mesh with its labels through the core loader; false when the files are absent.
bool read_psb(const std::string& off_path, const std::string& labels_path, LabeledInput& out) {
  if (!std::filesystem::exists(off_path) || !std::filesystem::exists(labels_path)) return false;
  LoadOptions options;
  options.labels = labels_path;
  const Mesh mesh = load_mesh(off_path, options);
  out.surface = mesh.to_surface();
  out.labels = mesh.label_names();
  out.sources.clear();
  for (int l = 0; l < static_cast<int>(out.labels.size()); ++l) out.sources.push_back(mesh.label_vertices(l));
  return true;
}

// A unit UV sphere with jittered rows (irregular triangles); "labels" are 8 caps around the
// directions (+-1, +-1, +-1), each the vertices within 0.5 rad.
LabeledInput sphere_input(int rings) {
  LabeledInput in;
  const int segments = 2 * rings;
  in.surface.vertices.push_back(Vec3(0, 0, 1));
  for (int i = 1; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const double theta = M_PI * i / rings, phi = 2 * M_PI * (j + 0.37 * (i % 3)) / segments;
      in.surface.vertices.push_back(
          Vec3(std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)));
    }
  in.surface.vertices.push_back(Vec3(0, 0, -1));
  const int south = static_cast<int>(in.surface.vertices.size()) - 1;
  auto id = [&](int i, int j) { return 1 + (i - 1) * segments + (j % segments); };
  for (int j = 0; j < segments; ++j) {
    in.surface.faces.push_back({0, id(1, j), id(1, j + 1)});
    in.surface.faces.push_back({south, id(rings - 1, j + 1), id(rings - 1, j)});
    for (int i = 1; i + 1 < rings; ++i) {
      in.surface.faces.push_back({id(i, j), id(i + 1, j), id(i + 1, j + 1)});
      in.surface.faces.push_back({id(i, j), id(i + 1, j + 1), id(i, j + 1)});
    }
  }
  for (int c = 0; c < 8; ++c) {
    const Vec3 axis = Vec3(c & 1 ? 1 : -1, c & 2 ? 1 : -1, c & 4 ? 1 : -1).normalized();
    std::vector<int> vs;
    for (int v = 0; v < in.surface.num_vertices(); ++v)
      if (in.surface.vertices[v].dot(axis) > std::cos(0.5)) vs.push_back(v);
    in.labels.push_back("cap" + std::to_string(c));
    in.sources.push_back(vs);
  }
  in.name = "sphere-" + std::to_string(in.surface.num_vertices());
  return in;
}

// Process CPU time of one call, all threads: the machine is shared, so wall time alone can
// mislead; cpu_ms / threads is what an idle machine would show.
double cpu_ms(const std::function<void()>& fn) {
  const std::clock_t c0 = std::clock();
  fn();
  return 1000.0 * static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
}

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

template <class Solver>
std::vector<std::vector<double>> descriptor(const Solver& solver, const LabeledInput& in) {
  std::vector<std::vector<double>> d(in.sources.size());
  tbb::parallel_for(std::size_t(0), in.sources.size(), [&](std::size_t l) { d[l] = solver.distance(in.sources[l]); });
  return d;
}

enum class Part { Exact, Cgal, Heat };

const std::vector<LabeledInput>& inputs_for(const Context& ctx) {
  static std::vector<LabeledInput> inputs;
  if (!inputs.empty()) return inputs;
  inputs.push_back(sphere_input(60));
  if (!ctx.shared_dir.empty())
    for (const char* id : {"1", "17"}) {
      LabeledInput in;
      const std::string base = ctx.shared_dir + "/data/psb/Human/" + id;
      if (read_psb(base + ".off", base + "_labels.txt", in)) {
        in.name = std::string("psb-human-") + id;
        inputs.push_back(std::move(in));
      }
    }
  return inputs;
}

// Every solver on the same inputs, one after the other, so that their rows stay comparable (the
// same meshes, sources and repetitions); each solver's block is marked.
// NOLINTNEXTLINE(readability-function-size): see above.
std::vector<Row> run(const Context& ctx, Part part) {
  std::vector<Row> rows;
  for (const LabeledInput& in : inputs_for(ctx)) {
    std::size_t total_sources = 0;
    for (const auto& s : in.sources) total_sources += s.size();
    const nlohmann::json sizes = {{"vertices", in.surface.num_vertices()},
                                  {"faces", in.surface.num_faces()},
                                  {"labels", in.labels.size()},
                                  {"sources_per_label", total_sources / std::max<std::size_t>(1, in.sources.size())}};
    const int labels = static_cast<int>(in.labels.size());

    // Ours, exact (the others are compared against it).
    const geodesic::ExactSolver exact(in.surface);
    std::vector<std::vector<double>> exact_d(labels);
    long long windows = 0;
    auto solve_all = [&] {
      windows = 0;
      for (int l = 0; l < labels; ++l) {
        exact_d[l] = exact.distance(in.sources[l]);
        windows += geodesic::ExactSolver::last_window_count();
      }
    };
    if (part != Part::Exact) {
      solve_all();
    } else {
      const double exact_label = median_ms(ctx.repeats, solve_all) / labels;
      rows.push_back({"geodesic/exact/label/" + in.name,
                      sizes,
                      exact_label,
                      350.0,
                      {{"windows_per_label", windows / std::max(1, labels)},
                       {"cpu_ms", cpu_ms(solve_all) / labels},
                       {"note", "one thread, mean over labels"}}});
      auto whole = [&] {
        const geodesic::ExactSolver solver(in.surface);
        descriptor(solver, in);
      };
      const double exact_descriptor = median_ms(ctx.repeats, whole);
      rows.push_back({"geodesic/exact/descriptor/" + in.name,
                      sizes,
                      exact_descriptor,
                      1500.0,
                      {{"cpu_ms", cpu_ms(whole)}, {"note", "constructor + all labels, tbb::parallel_for"}}});
    }

    // CGAL's exact solver, one run, sequential (it is the reference, not a contender).
    if (part == Part::Cgal) {
      const auto t0 = std::chrono::steady_clock::now();
      const geodesic::ExactReferenceSolver cgal(in.surface);
      double worst = 0.0, largest = 0.0;
      for (int l = 0; l < labels; ++l) {
        const auto d = cgal.distance(in.sources[l]);
        for (std::size_t v = 0; v < d.size(); ++v)
          if (std::isfinite(d[v])) {
            worst = std::max(worst, std::abs(d[v] - exact_d[l][v]));
            largest = std::max(largest, d[v]);
          }
      }
      rows.push_back({"geodesic/cgal-exact/descriptor/" + in.name,
                      sizes,
                      ms_since(t0),
                      0.0,
                      {{"note", "one sequential run"}, {"max_diff_vs_ours_rel", worst / std::max(largest, 1e-300)}}});
    }

    if (part != Part::Heat) continue;
    // Heat.
    auto construct = [&] { geodesic::HeatSolver solver(in.surface); };
    const double heat_pre = median_ms(ctx.repeats, construct);
    const double heat_pre_cpu = cpu_ms(construct);
    const geodesic::HeatSolver heat(in.surface);
    std::vector<std::vector<double>> heat_d(labels);
    auto heat_all = [&] {
      for (int l = 0; l < labels; ++l) heat_d[l] = heat.distance(in.sources[l]);
    };
    const double heat_label = median_ms(ctx.repeats, heat_all) / labels;
    const double heat_label_cpu = cpu_ms(heat_all) / labels;
    double mean_err = 0.0, max_err = 0.0;
    for (int l = 0; l < labels; ++l) {
      double largest = 0.0, sum = 0.0, worst = 0.0;
      int count = 0;
      for (std::size_t v = 0; v < exact_d[l].size(); ++v)
        if (std::isfinite(exact_d[l][v])) largest = std::max(largest, exact_d[l][v]);
      for (std::size_t v = 0; v < exact_d[l].size(); ++v)
        if (std::isfinite(exact_d[l][v]) && std::isfinite(heat_d[l][v])) {
          const double e = std::abs(heat_d[l][v] - exact_d[l][v]) / largest;
          sum += e;
          worst = std::max(worst, e);
          ++count;
        }
      mean_err += sum / std::max(1, count) / labels;
      max_err = std::max(max_err, worst);
    }
    rows.push_back({"geodesic/heat/precompute/" + in.name,
                    sizes,
                    heat_pre,
                    0.0,
                    {{"flips", heat.flips()}, {"cpu_ms", heat_pre_cpu}}});
    rows.push_back({"geodesic/heat/label/" + in.name,
                    sizes,
                    heat_label,
                    0.0,
                    {{"cpu_ms", heat_label_cpu}, {"note", "one thread, mean over labels"}}});
    auto heat_whole = [&] {
      const geodesic::HeatSolver solver(in.surface);
      descriptor(solver, in);
    };
    const double heat_descriptor = median_ms(ctx.repeats, heat_whole);
    rows.push_back(
        {"geodesic/heat/descriptor/" + in.name,
         sizes,
         heat_descriptor,
         150.0,
         {{"mean_err_vs_exact_rel", mean_err},
          {"max_err_vs_exact_rel", max_err},
          {"cpu_ms", cpu_ms(heat_whole)},
          {"note", "constructor + all labels, tbb::parallel_for; errors per label / its largest distance"}}});
  }
  return rows;
}

const Registration reg_exact{"geodesic/exact", [](const Context& c) { return run(c, Part::Exact); }};
const Registration reg_cgal{"geodesic/cgal", [](const Context& c) { return run(c, Part::Cgal); }};
const Registration reg_heat{"geodesic/heat", [](const Context& c) { return run(c, Part::Heat); }};

}  // namespace
}  // namespace graft::bench::geodesic_bench
