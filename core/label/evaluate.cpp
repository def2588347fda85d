#include "core/label/evaluate.hpp"

#include <algorithm>
#include <chrono>
#include <map>
#include <random>

#include "core/mesh/io.hpp"
#include "core/semantic/database.hpp"
#include "core/util/error.hpp"
#include "core/util/timing.hpp"

namespace graft::label {
namespace {

MeshScore score_mesh(const Model& model, const LabeledMesh& m, std::vector<int> truth) {
  MeshScore s;
  s.path = m.path.string();
  s.category = m.category;
  s.faces = m.prepared.surface.num_faces();
  s.feature_ms = m.prepared.feature_ms;
  const auto t0 = std::chrono::steady_clock::now();
  const LabelResult r = apply(model, m.prepared);
  s.label_ms = ms_since(t0);
  s.accuracy = labeling_accuracy(m.prepared.graph.area, truth, r.labels);
  s.accuracy_unary = labeling_accuracy(m.prepared.graph.area, truth, r.unary);
  s.labels = r.labels;
  s.unary = r.unary;
  s.truth = std::move(truth);
  return s;
}

// Adds the pairs of `scores` (indices into it) of one category to `c`.
void add_pairs(const std::vector<MeshScore>& scores, const std::vector<const LabeledMesh*>& meshes,
               const std::vector<int>& idx, CategoryScore& c, double& eq5, double& eq5u, int& pairs) {
  for (std::size_t a = 0; a < idx.size(); ++a) {
    for (std::size_t b = a + 1; b < idx.size(); ++b) {
      const MeshScore &s = scores[idx[a]], &t = scores[idx[b]];
      const auto &as = meshes[idx[a]]->prepared.graph.area, &at = meshes[idx[b]]->prepared.graph.area;
      eq5 += pair_accuracy(as, s.truth, s.labels, at, t.truth, t.labels);
      eq5u += pair_accuracy(as, s.truth, s.unary, at, t.truth, t.unary);
      ++pairs;
    }
  }
  (void)c;
}

}  // namespace

Dataset load_dataset(const fs::path& dir, const FeatureOptions& options, const ProgressFn& progress,
                     const std::vector<std::string>& only) {
  Dataset d;
  d.dir = dir;
  const auto files = semantic::Database::scan(dir);
  std::vector<std::pair<fs::path, std::string>> todo;
  for (const auto& p : files) {
    const auto rel = fs::relative(p.parent_path(), dir).string();
    const std::string cat = rel == "." ? fs::path(dir).filename().string() : rel;
    if (!only.empty() && std::find(only.begin(), only.end(), cat) == only.end()) continue;
    todo.emplace_back(p, cat);
  }
  std::size_t done = 0;
  for (const auto& [p, cat] : todo) {
    try {
      const Mesh mesh = load_mesh(p);
      if (!mesh.has_labels()) {
        d.warnings.push_back(p.string() + ": no labels, skipped");
      } else {
        LabeledMesh m;
        m.path = p;
        m.category = cat;
        m.labels = mesh.labels();
        m.prepared = prepare(mesh.to_surface(), options);
        d.meshes.push_back(std::move(m));
      }
    } catch (const InputError& e) {
      d.warnings.push_back(std::string(e.what()) + " (skipped)");
    }
    if (progress) progress(++done, todo.size(), p.filename().string());
  }
  if (d.meshes.empty()) throw InputError(dir.string() + ": no labeled mesh found");
  return d;
}

std::vector<std::string> label_space(const std::vector<const LabeledMesh*>& meshes) {
  std::map<std::string, std::string> by_key;
  for (const auto* m : meshes)
    for (const auto& n : m->labels.names) by_key.emplace(label_key(n), n);
  std::vector<std::string> out;
  for (const auto& [k, n] : by_key) out.push_back(n);
  return out;
}

std::vector<Example> examples(const std::vector<const LabeledMesh*>& meshes, const std::vector<std::string>& names) {
  Model space;
  space.labels = names;
  std::vector<Example> out;
  for (const auto* m : meshes)
    out.push_back({&m->prepared, model_labels_of(space, m->labels, m->path.string()), m->path.string()});
  return out;
}

Evaluation evaluate(const Model& model, const Dataset& data) {
  Evaluation ev;
  std::map<std::string, std::vector<int>> by_cat;
  std::vector<const LabeledMesh*> ptrs;
  for (const auto& m : data.meshes) {
    // Check every mesh first so that a label mismatch fails before any work.
    model_labels_of(model, m.labels, m.path.string());
  }
  for (const auto& m : data.meshes) {
    by_cat[m.category].push_back(static_cast<int>(ev.meshes.size()));
    ptrs.push_back(&m);
    ev.meshes.push_back(score_mesh(model, m, model_labels_of(model, m.labels, m.path.string())));
  }
  for (const auto& [cat, idx] : by_cat) {
    CategoryScore c;
    c.category = cat;
    c.meshes = static_cast<int>(idx.size());
    for (int i : idx) {
      c.accuracy += ev.meshes[i].accuracy / idx.size();
      c.accuracy_unary += ev.meshes[i].accuracy_unary / idx.size();
      c.faces_mean += static_cast<double>(ev.meshes[i].faces) / idx.size();
    }
    double eq5 = 0, eq5u = 0;
    int pairs = 0;
    add_pairs(ev.meshes, ptrs, idx, c, eq5, eq5u, pairs);
    c.pairs = pairs;
    c.eq5 = pairs ? eq5 / pairs : 0;
    c.eq5_unary = pairs ? eq5u / pairs : 0;
    ev.categories.push_back(c);
  }
  return ev;
}

Evaluation cross_validate(const Dataset& data, const SplitOptions& o, const ProgressFn& progress) {
  Evaluation ev;
  std::map<std::string, std::vector<const LabeledMesh*>> by_cat;
  for (const auto& m : data.meshes) by_cat[m.category].push_back(&m);
  std::size_t step = 0, steps = 0;
  for (const auto& [cat, ms] : by_cat) if (ms.size() >= 3) steps += o.splits;
  for (const auto& [cat, all] : by_cat) {
    if (all.size() < 3) continue;
    const std::vector<std::string> names = label_space(all);
    CategoryScore c;
    c.category = cat;
    c.meshes = static_cast<int>(all.size());
    for (const auto* m : all) c.faces_mean += static_cast<double>(m->prepared.surface.num_faces()) / all.size();
    double eq5 = 0, eq5u = 0;
    int pairs = 0, tested = 0;
    for (int split = 0; split < o.splits; ++split) {
      std::vector<const LabeledMesh*> order = all;
      std::mt19937 rng(o.seed + 7919u * static_cast<unsigned>(split));
      std::shuffle(order.begin(), order.end(), rng);
      const int ntrain = std::clamp(static_cast<int>(std::lround(o.train_fraction * order.size())), 1,
                                    static_cast<int>(order.size()) - 2);
      const std::vector<const LabeledMesh*> train_set(order.begin(), order.begin() + ntrain);
      const std::vector<const LabeledMesh*> test_set(order.begin() + ntrain, order.end());
      const auto t0 = std::chrono::steady_clock::now();
      TrainOptions to = o.train;
      to.seed = o.seed + static_cast<unsigned>(split);
      const Model model = train(names, examples(train_set, names), to);
      c.train_ms += ms_since(t0) / o.splits;
      std::vector<MeshScore> scores;
      std::vector<int> idx;
      for (const auto* m : test_set) {
        idx.push_back(static_cast<int>(scores.size()));
        scores.push_back(score_mesh(model, *m, model_labels_of(model, m->labels, m->path.string())));
        c.accuracy += scores.back().accuracy;
        c.accuracy_unary += scores.back().accuracy_unary;
        ++tested;
      }
      add_pairs(scores, test_set, idx, c, eq5, eq5u, pairs);
      for (auto& s : scores) {
        s.labels.clear();
        s.unary.clear();
        s.truth.clear();
        ev.meshes.push_back(std::move(s));
      }
      if (progress) progress(++step, steps, cat + " split " + std::to_string(split + 1));
    }
    c.pairs = pairs;
    c.eq5 = pairs ? eq5 / pairs : 0;
    c.eq5_unary = pairs ? eq5u / pairs : 0;
    c.accuracy = tested ? c.accuracy / tested : 0;
    c.accuracy_unary = tested ? c.accuracy_unary / tested : 0;
    ev.categories.push_back(c);
  }
  return ev;
}

nlohmann::json Evaluation::to_json() const {
  nlohmann::json j;
  j["meshes"] = nlohmann::json::array();
  for (const auto& m : meshes)
    j["meshes"].push_back({{"path", m.path}, {"category", m.category}, {"faces", m.faces}, {"accuracy", m.accuracy},
                           {"accuracy_unary", m.accuracy_unary}, {"label_ms", m.label_ms}, {"feature_ms", m.feature_ms}});
  j["categories"] = nlohmann::json::object();
  for (const auto& c : categories)
    j["categories"][c.category] = {{"meshes", c.meshes}, {"pairs", c.pairs}, {"faces_mean", c.faces_mean},
                                   {"eq5", c.eq5}, {"eq5_unary", c.eq5_unary}, {"accuracy", c.accuracy},
                                   {"accuracy_unary", c.accuracy_unary}, {"train_ms", c.train_ms}};
  return j;
}

}  // namespace graft::label
