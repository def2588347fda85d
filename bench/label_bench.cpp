// Learned labeling (van Kaick et al. 2011, "Prior Knowledge for Part Correspondence"): features,
// the symmetry plane, training on one PSB category or the generated bipeds, labeling one mesh,
// jointly labeling one pair.
#include <algorithm>
#include <chrono>
#include <ctime>
#include <functional>
#include <filesystem>

#include "bench/bench.hpp"
#include "core/label/evaluate.hpp"
#include "core/label/joint.hpp"
#include "core/label/model.hpp"
#include "core/mesh/io.hpp"

namespace graft::bench::label_bench {
namespace {

namespace fs = std::filesystem;

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// Process CPU time of one call, all threads: on the shared machine the wall time of a one-shot
// step (training) mostly measures the other processes.
double cpu_ms(const std::function<void()>& fn) {
  const std::clock_t c0 = std::clock();
  fn();
  return 1000.0 * static_cast<double>(std::clock() - c0) / CLOCKS_PER_SEC;
}

// The generated bipeds of the default database (low resolution): features per mesh, training on
// all but the last (as the end-to-end test does), labeling the last one. Runs without ../shared.
std::vector<Row> generated_bipeds(const Context& ctx) {
#ifdef GRAFT_DEFAULT_DB
  const fs::path dir = fs::path(GRAFT_DEFAULT_DB) / "biped";
#else
  const fs::path dir;
#endif
  std::vector<fs::path> files;
  if (!dir.empty() && fs::is_directory(dir))
    for (const auto& e : fs::directory_iterator(dir)) {
      const std::string n = e.path().filename().string();
      if (n.size() > 7 && n.substr(n.size() - 7) == "_lo.off") files.push_back(e.path());
    }
  if (files.size() < 3) return {};
  std::sort(files.begin(), files.end());
  label::TrainOptions o;
  std::vector<label::LabeledMesh> meshes;
  long faces = 0;
  double feature_ms = 0, feature_cpu = 0;
  for (const auto& f : files) {
    const Mesh mesh = load_mesh(f, {true, std::nullopt, true});
    label::LabeledMesh m;
    m.path = f;
    m.category = "biped";
    m.labels = mesh.labels();
    feature_cpu += cpu_ms([&] { m.prepared = label::prepare(mesh.to_surface(), o.features); });
    faces += m.prepared.surface.num_faces();
    feature_ms += m.prepared.feature_ms;
    meshes.push_back(std::move(m));
  }
  const int n = static_cast<int>(meshes.size());
  std::vector<Row> rows;
  rows.push_back({"label/features/generated-biped",
                  {{"meshes", n}, {"faces_mean", faces / n}},
                  feature_ms / n,
                  0.0,
                  {{"cpu_ms", feature_cpu / n}}});
  std::vector<const label::LabeledMesh*> train_set;
  long train_faces = 0;
  for (int i = 0; i + 1 < n; ++i) {
    train_set.push_back(&meshes[i]);
    train_faces += meshes[i].prepared.surface.num_faces();
  }
  const auto names = label::label_space(train_set);
  const auto ex = label::examples(train_set, names);
  label::Model model;
  const auto t0 = std::chrono::steady_clock::now();
  const double train_cpu = cpu_ms([&] { model = label::train(names, ex, o); });
  rows.push_back(
      {"label/train-features-excluded/generated-biped",
       {{"meshes", train_set.size()}, {"faces", train_faces}, {"labels", names.size()}, {"rounds", o.boost.rounds}},
       ms_since(t0),
       0.0,
       {{"cpu_ms", train_cpu},
        {"features_excluded", true},
        {"lambda", model.params.lambda},
        {"mu", model.params.mu},
        {"nu", model.params.nu}}});
  const auto& held = meshes.back();
  label::LabelResult r;
  const Timing t = measure(ctx.repeats, [&] { r = label::apply(model, held.prepared); });
  const std::vector<int> truth = label::model_labels_of(model, held.labels, held.path.string());
  rows.push_back({"label/apply-features-excluded/generated-biped",
                  {{"faces", held.prepared.surface.num_faces()}, {"labels", names.size()}},
                  t.wall_ms,
                  0.0,
                  {{"cpu_ms", t.cpu_ms},
                   {"features_ms", held.prepared.feature_ms},
                   {"accuracy", label::labeling_accuracy(held.prepared.graph.area, truth, r.labels)}}});
  // Joint labeling (Sec. 5) of the held-out biped with the one before it: classifiers and graph
  // cuts of both, feature pairing, joint graph cut (features excluded).
  const auto& partner = meshes[n - 2];
  label::JointResult j;
  const Timing tj = measure(ctx.repeats, [&] { j = label::label_pair(model, partner.prepared, held.prepared); });
  rows.push_back(
      {"label/pair-features-excluded/generated-biped",
       {{"faces", partner.prepared.surface.num_faces() + held.prepared.surface.num_faces()}, {"labels", names.size()}},
       tj.wall_ms,
       0.0,
       {{"cpu_ms", tj.cpu_ms},
        {"inter_arcs", j.inter_arcs},
        {"nu", j.nu},
        {"accuracy", label::labeling_accuracy(held.prepared.graph.area, truth, j.b.labels)}}});
  return rows;
}

// One category of the PSB folder: features per mesh, the symmetry plane of the first mesh alone,
// training on the first 6 meshes (as in a 60 % split; features computed before, not timed in it),
// labeling the first of the other meshes (classifiers + graph cut only; its feature time, from
// the features row's computation, is reported beside as features_ms, not timed again).
std::vector<Row> psb_category(const Context& ctx, const std::string& category) {
  const fs::path dir = fs::path(ctx.shared_dir) / "data" / "psb" / category;
  if (ctx.shared_dir.empty() || !fs::is_directory(dir)) return {};
  label::TrainOptions o;
  const label::Dataset data = label::load_dataset(dir, o.features);
  std::vector<Row> rows;
  long faces = 0;
  double feature_ms = 0;
  for (const auto& m : data.meshes) {
    faces += m.prepared.surface.num_faces();
    feature_ms += m.prepared.feature_ms;
  }
  const int n = static_cast<int>(data.meshes.size());
  rows.push_back({"label/features/psb-" + category,
                  {{"meshes", n}, {"faces_mean", faces / std::max(1, n)}},
                  feature_ms / std::max(1, n),
                  0.0,
                  nullptr});
  // The mirror plane alone (part of the features above): candidates, refinement, CGAL queries.
  const label::PreparedMesh& first = data.meshes.front().prepared;
  label::SymmetryPlane plane;
  const Timing sym = measure(ctx.repeats, [&] { plane = label::reflective_symmetry(first.surface, first.graph); });
  rows.push_back({"label/symmetry-plane/psb-" + category,
                  {{"faces", first.surface.num_faces()}},
                  sym.wall_ms,
                  0.0,
                  {{"cpu_ms", sym.cpu_ms}, {"mirror_cost", plane.cost}}});
  std::vector<const label::LabeledMesh*> train_set, test_set;
  for (int i = 0; i < n; ++i) (i < std::min(6, n - 1) ? train_set : test_set).push_back(&data.meshes[i]);
  long train_faces = 0;
  for (const auto* m : train_set) train_faces += m->prepared.surface.num_faces();
  const auto names = label::label_space(train_set);
  const auto ex = label::examples(train_set, names);
  auto t0 = std::chrono::steady_clock::now();
  label::Model model;
  const double train_cpu = cpu_ms([&] { model = label::train(names, ex, o); });
  const double train_ms = ms_since(t0);
  rows.push_back(
      {"label/train-features-excluded/psb-" + category,
       {{"meshes", train_set.size()}, {"faces", train_faces}, {"labels", names.size()}, {"rounds", o.boost.rounds}},
       train_ms + 0.0,
       0.0,
       {{"cpu_ms", train_cpu},
        {"features_excluded", true},
        {"lambda", model.params.lambda},
        {"mu", model.params.mu},
        {"nu", model.params.nu}}});
  if (test_set.empty()) return rows;
  const auto* m = test_set.front();
  const Timing label_t = measure(ctx.repeats, [&] { label::apply(model, m->prepared); });
  const double label_ms = label_t.wall_ms;
  rows.push_back({"label/apply-features-excluded/psb-" + category,
                  {{"faces", m->prepared.surface.num_faces()}, {"labels", names.size()}},
                  label_ms,
                  0.0,
                  {{"cpu_ms", label_t.cpu_ms},
                   {"features_ms", m->prepared.feature_ms},
                   {"total_ms", label_ms + m->prepared.feature_ms}}});
  return rows;
}

const Registration reg_human("label/psb-human", [](const Context& c) { return psb_category(c, "Human"); });
const Registration reg_generated("label/generated-biped", generated_bipeds);
const Registration reg_fourleg("label/psb-fourleg", [](const Context& c) { return psb_category(c, "FourLeg"); });

}  // namespace
}  // namespace graft::bench::label_bench
