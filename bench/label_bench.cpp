// Learned labeling (seed 000): features, training one PSB category, labeling one mesh.
#include <chrono>
#include <filesystem>

#include "bench/bench.hpp"
#include "core/label/evaluate.hpp"
#include "core/label/model.hpp"

namespace graft::bench {
namespace {

namespace fs = std::filesystem;

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// One category of the PSB folder: features per mesh, training on 6 meshes (as in a 60 % split),
// labeling each of the other meshes (classifiers + graph cut, and features included).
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
  rows.push_back({"label/features/psb-" + category, {{"meshes", n}, {"faces_mean", faces / std::max(1, n)}},
                  feature_ms / std::max(1, n), 0.0, nullptr});
  std::vector<const label::LabeledMesh*> train_set, test_set;
  for (int i = 0; i < n; ++i) (i < std::min(6, n - 1) ? train_set : test_set).push_back(&data.meshes[i]);
  long train_faces = 0;
  for (const auto* m : train_set) train_faces += m->prepared.surface.num_faces();
  const auto names = label::label_space(train_set);
  const auto ex = label::examples(train_set, names);
  auto t0 = std::chrono::steady_clock::now();
  const label::Model model = label::train(names, ex, o);
  const double train_ms = ms_since(t0);
  rows.push_back({"label/train/psb-" + category,
                  {{"meshes", train_set.size()}, {"faces", train_faces}, {"labels", names.size()},
                   {"rounds", o.boost.rounds}},
                  train_ms + 0.0, 0.0, {{"features_excluded", true}, {"lambda", model.params.lambda}, {"mu", model.params.mu}}});
  if (test_set.empty()) return rows;
  const auto* m = test_set.front();
  const double label_ms = median_ms(ctx.repeats, [&] { label::apply(model, m->prepared); });
  rows.push_back({"label/apply/psb-" + category, {{"faces", m->prepared.surface.num_faces()}, {"labels", names.size()}},
                  label_ms, 0.0, {{"features_ms", m->prepared.feature_ms},
                                  {"total_ms", label_ms + m->prepared.feature_ms}}});
  return rows;
}

const Registration reg_human("label/psb-human", [](const Context& c) { return psb_category(c, "Human"); });
const Registration reg_fourleg("label/psb-fourleg", [](const Context& c) { return psb_category(c, "FourLeg"); });

}  // namespace
}  // namespace graft::bench
