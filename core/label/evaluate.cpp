#include "core/label/evaluate.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <random>

#include "core/label/joint.hpp"
#include "core/mesh/io.hpp"
#include "core/semantic/database.hpp"
#include "core/util/error.hpp"
#include "core/util/timing.hpp"

namespace graft::label {
namespace {

MeshScore score_mesh(const Model& model, const LabeledMesh& m, std::vector<int> truth, LabelResult* keep = nullptr) {
  MeshScore s;
  s.path = m.path.string();
  s.category = m.category;
  s.faces = m.prepared.surface.num_faces();
  s.feature_ms = m.prepared.feature_ms;
  const auto t0 = std::chrono::steady_clock::now();
  LabelResult r = apply(model, m.prepared);
  s.label_ms = ms_since(t0);
  s.accuracy = labeling_accuracy(m.prepared.graph.area, truth, r.labels);
  s.accuracy_unary = labeling_accuracy(m.prepared.graph.area, truth, r.unary);
  s.labels = r.labels;
  s.unary = r.unary;
  s.truth = std::move(truth);
  if (keep) *keep = std::move(r);
  return s;
}

// Sums over the pairs of `scores` (indices into it) of one category: Eq. 5 of the graph-cut, the
// unary and the joint labeling, and the joint labeling's per-mesh accuracy (both meshes).
struct PairSums {
  double eq5 = 0, eq5u = 0, eq5j = 0, accj = 0, joint_ms = 0, arcs = 0;
  int pairs = 0;
};
void add_pairs(const Model& model, const std::vector<MeshScore>& scores, const std::vector<LabelResult>& results,
               const std::vector<const LabeledMesh*>& meshes, const std::vector<int>& idx, int split, PairSums& sum,
               std::vector<PairScore>& out) {
  std::vector<std::array<int, 2>> pairs;
  for (std::size_t a = 0; a < idx.size(); ++a)
    for (std::size_t b = a + 1; b < idx.size(); ++b) pairs.push_back({idx[a], idx[b]});
  const bool joint = model.assignment.trained;
  std::vector<PairSums> each(pairs.size());
  tbb::parallel_for(std::size_t{0}, pairs.size(), [&](std::size_t k) {
    const int ia = pairs[k][0], ib = pairs[k][1];
    const MeshScore &s = scores[ia], &t = scores[ib];
    const PreparedMesh &A = meshes[ia]->prepared, &B = meshes[ib]->prepared;
    PairSums& p = each[k];
    p.eq5 = pair_accuracy(A.graph.area, s.truth, s.labels, B.graph.area, t.truth, t.labels);
    p.eq5u = pair_accuracy(A.graph.area, s.truth, s.unary, B.graph.area, t.truth, t.unary);
    if (!joint) return;
    const auto t0 = std::chrono::steady_clock::now();
    const std::vector<InterArc> arcs = inter_mesh_arcs(model.assignment, A.features, B.features);
    const JointResult j = joint_labeling(model, A, results[ia], B, results[ib], arcs, model.params);
    p.joint_ms = ms_since(t0);
    p.arcs = static_cast<double>(arcs.size());
    p.eq5j = pair_accuracy(A.graph.area, s.truth, j.a.labels, B.graph.area, t.truth, j.b.labels);
    p.accj = 0.5 * (labeling_accuracy(A.graph.area, s.truth, j.a.labels) +
                    labeling_accuracy(B.graph.area, t.truth, j.b.labels));
  });
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const PairSums& p = each[k];
    const double nan = std::numeric_limits<double>::quiet_NaN();
    out.push_back({meshes[pairs[k][0]]->category, scores[pairs[k][0]].path, scores[pairs[k][1]].path, split, p.eq5,
                   p.eq5u, joint ? p.eq5j : nan, joint ? p.accj : nan, static_cast<int>(p.arcs)});
    sum.eq5 += p.eq5;
    sum.eq5u += p.eq5u;
    sum.eq5j += p.eq5j;
    sum.accj += p.accj;
    sum.joint_ms += p.joint_ms;
    sum.arcs += p.arcs;
    ++sum.pairs;
  }
  if (!joint) sum.eq5j = sum.accj = std::numeric_limits<double>::quiet_NaN();
}

void finish(CategoryScore& c, const PairSums& p) {
  c.pairs = p.pairs;
  c.eq5 = p.pairs ? p.eq5 / p.pairs : 0;
  c.eq5_unary = p.pairs ? p.eq5u / p.pairs : 0;
  c.eq5_joint = p.pairs ? p.eq5j / p.pairs : 0;
  c.accuracy_joint = p.pairs ? p.accj / p.pairs : 0;
  c.joint_ms = p.pairs ? p.joint_ms / p.pairs : 0;
  c.inter_arcs = p.pairs ? p.arcs / p.pairs : 0;
}

}  // namespace

std::map<fs::path, std::string> creature_keys(const fs::path& dir, std::vector<std::string>& warnings) {
  std::map<fs::path, std::string> out;
  std::error_code ec;
  fs::path at = fs::absolute(dir, ec);
  for (; !at.empty(); at = at.parent_path()) {
    const fs::path file = at / "manifest.json";
    if (fs::is_regular_file(file, ec)) {
      try {
        std::ifstream in(file);
        const auto j = nlohmann::json::parse(in);
        if (j.value("generator", "") != "graft generate") return out;
        for (const auto& m : j.at("meshes")) {
          std::vector<std::string> files{m.at("files").at("mesh").get<std::string>()};
          for (const auto& o : m.at("same_creature_as")) files.push_back(o.get<std::string>());
          const std::string key = (at / *std::min_element(files.begin(), files.end())).lexically_normal().string();
          out[(at / files[0]).lexically_normal()] = key;
        }
      } catch (const std::exception& e) {
        warnings.push_back(file.string() + ": " + e.what() + " (twins of a creature not kept together)");
        out.clear();
      }
      return out;
    }
    if (at == at.parent_path()) break;
  }
  return out;
}

Split split_category(const std::vector<const LabeledMesh*>& all, const SplitOptions& o, int split) {
  // Whole creatures, in the order their first mesh comes: with one mesh per creature (PSB) the
  // shuffle below is the same as of the meshes themselves.
  std::vector<std::vector<const LabeledMesh*>> groups;
  std::map<std::string, std::size_t> group_of;
  for (const auto* m : all) {
    const std::string key = m->creature.empty() ? m->path.string() : m->creature;
    const auto [it, fresh] = group_of.emplace(key, groups.size());
    if (fresh) groups.emplace_back();
    groups[it->second].push_back(m);
  }
  if (all.size() < 3 || groups.size() < 2) return {};
  std::mt19937 rng(o.seed + 7919u * static_cast<unsigned>(split));
  std::shuffle(groups.begin(), groups.end(), rng);
  const int n = static_cast<int>(all.size());
  const int ntrain = std::clamp(static_cast<int>(std::lround(o.train_fraction * n)), 1, n - 2);
  Split s;
  std::size_t g = 0;
  for (; g < groups.size(); ++g) {
    const int after = static_cast<int>(s.train.size() + groups[g].size());
    if (static_cast<int>(s.train.size()) >= ntrain || (n - after < 2 && !s.train.empty())) break;
    s.train.insert(s.train.end(), groups[g].begin(), groups[g].end());
  }
  for (; g < groups.size(); ++g) s.test.insert(s.test.end(), groups[g].begin(), groups[g].end());
  if (s.test.size() < 2) return {};
  return s;
}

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
  const auto creatures = creature_keys(dir, d.warnings);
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
        std::error_code ec;
        const auto c = creatures.find(fs::absolute(p, ec).lexically_normal());
        if (c != creatures.end()) m.creature = c->second;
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
  std::vector<LabelResult> results(data.meshes.size());
  for (const auto& m : data.meshes) {
    by_cat[m.category].push_back(static_cast<int>(ev.meshes.size()));
    ptrs.push_back(&m);
    ev.meshes.push_back(
        score_mesh(model, m, model_labels_of(model, m.labels, m.path.string()), &results[ptrs.size() - 1]));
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
    PairSums p;
    add_pairs(model, ev.meshes, results, ptrs, idx, 0, p, ev.pairs);
    finish(c, p);
    c.nu = {model.params.nu};
    c.lambda = {model.params.lambda};
    c.mu = {model.params.mu};
    c.context = {!model.stage1.empty()};
    ev.categories.push_back(c);
  }
  return ev;
}

Evaluation cross_validate(const Dataset& data, const SplitOptions& o, const ProgressFn& progress) {
  Evaluation ev;
  std::map<std::string, std::vector<const LabeledMesh*>> by_cat;
  for (const auto& m : data.meshes) by_cat[m.category].push_back(&m);
  std::size_t step = 0, steps = 0;
  for (const auto& [cat, ms] : by_cat)
    if (!split_category(ms, o, 0).train.empty()) steps += o.splits;
  for (const auto& [cat, all] : by_cat) {
    if (split_category(all, o, 0).train.empty()) continue;
    CategoryScore c;
    c.category = cat;
    c.meshes = static_cast<int>(all.size());
    for (const auto* m : all) c.faces_mean += static_cast<double>(m->prepared.surface.num_faces()) / all.size();
    // The confusion's rows: every label of the category (the training splits' labels first
    // would differ from split to split); columns past a split's model labels stay 0.
    c.labels = label_space(all);
    c.confusion.assign(c.labels.size(), std::vector<double>(c.labels.size(), 0.0));
    Model category_space;
    category_space.labels = c.labels;
    PairSums sums;
    int tested = 0;
    for (int split = 0; split < o.splits; ++split) {
      const Split sp = split_category(all, o, split);
      if (sp.train.empty()) {  // this shuffle put too large a creature first
        if (progress) progress(++step, steps, cat + " split " + std::to_string(split + 1) + " (not splittable)");
        continue;
      }
      const std::vector<const LabeledMesh*>& train_set = sp.train;
      const std::vector<const LabeledMesh*>& test_set = sp.test;
      // Only what the training meshes show: the test meshes are new meshes to the model.
      const std::vector<std::string> names = label_space(train_set);
      Model train_space;
      train_space.labels = names;
      // A test face's truth: its label's index in the model, or past the model's labels (never
      // predicted, so wrong) for a label no training mesh has.
      auto truth_of = [&](const LabeledMesh& m) {
        std::vector<int> t = model_labels_of(category_space, m.labels, m.path.string());
        for (int& l : t)
          if (l >= 0) {
            const int k = train_space.find(c.labels[l]);
            l = k >= 0 ? k : static_cast<int>(names.size()) + l;
          }
        return t;
      };
      // From the model's index (or past it) back to the category's, for the confusion.
      auto category_index = [&](int l) {
        return l < static_cast<int>(names.size()) ? category_space.find(names[l]) : l - static_cast<int>(names.size());
      };
      const auto t0 = std::chrono::steady_clock::now();
      TrainOptions to = o.train;
      to.seed = o.seed + static_cast<unsigned>(split);
      const Model model = train(names, examples(train_set, names), to);
      c.train_ms += ms_since(t0) / o.splits;
      c.nu.push_back(model.params.nu);
      c.lambda.push_back(model.params.lambda);
      c.mu.push_back(model.params.mu);
      c.context.push_back(!model.stage1.empty());
      c.split_labels.push_back(model.labels);
      std::vector<MeshScore> scores;
      std::vector<LabelResult> results(test_set.size());
      std::vector<int> idx;
      for (const auto* m : test_set) {
        idx.push_back(static_cast<int>(scores.size()));
        scores.push_back(score_mesh(model, *m, truth_of(*m), &results[idx.back()]));
        c.accuracy += scores.back().accuracy;
        c.accuracy_unary += scores.back().accuracy_unary;
        ++tested;
        const MeshScore& ms = scores.back();
        const auto& area = m->prepared.graph.area;
        double total = 0;
        for (std::size_t f = 0; f < ms.truth.size(); ++f)
          if (ms.truth[f] >= 0) total += area[f];
        for (std::size_t f = 0; f < ms.truth.size(); ++f)
          if (ms.truth[f] >= 0 && total > 0)
            c.confusion[category_index(ms.truth[f])][category_index(ms.labels[f])] += area[f] / total;
      }
      add_pairs(model, scores, results, test_set, idx, split + 1, sums, ev.pairs);
      for (auto& s : scores) {
        s.labels.clear();
        s.unary.clear();
        s.truth.clear();
        ev.meshes.push_back(std::move(s));
      }
      if (progress) progress(++step, steps, cat + " split " + std::to_string(split + 1));
    }
    finish(c, sums);
    for (auto& row : c.confusion)
      for (double& x : row) x = tested ? x / tested : 0;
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
    j["meshes"].push_back({{"path", m.path},
                           {"category", m.category},
                           {"faces", m.faces},
                           {"accuracy", m.accuracy},
                           {"accuracy_unary", m.accuracy_unary},
                           {"label_ms", m.label_ms},
                           {"feature_ms", m.feature_ms}});
  auto number_or_null = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); };
  j["pairs"] = nlohmann::json::array();
  for (const auto& p : pairs)
    j["pairs"].push_back({{"category", p.category},
                          {"a", p.a},
                          {"b", p.b},
                          {"split", p.split},
                          {"eq5", p.eq5},
                          {"eq5_unary", p.eq5_unary},
                          {"eq5_joint", number_or_null(p.eq5_joint)},
                          {"accuracy_joint", number_or_null(p.accuracy_joint)},
                          {"inter_arcs", p.inter_arcs}});
  j["categories"] = nlohmann::json::object();
  for (const auto& c : categories) {
    j["categories"][c.category] = {{"meshes", c.meshes},
                                   {"pairs", c.pairs},
                                   {"faces_mean", c.faces_mean},
                                   {"eq5", c.eq5},
                                   {"eq5_unary", c.eq5_unary},
                                   {"accuracy", c.accuracy},
                                   {"accuracy_unary", c.accuracy_unary},
                                   {"train_ms", c.train_ms},
                                   // null (NaN) without an assignment classifier
                                   {"eq5_joint", number_or_null(c.eq5_joint)},
                                   {"accuracy_joint", number_or_null(c.accuracy_joint)},
                                   {"joint_ms", c.joint_ms},
                                   {"inter_arcs", c.inter_arcs},
                                   {"nu", c.nu},
                                   {"lambda", c.lambda},
                                   {"mu", c.mu},
                                   {"context", c.context}};
    if (!c.split_labels.empty()) j["categories"][c.category]["labels_per_split"] = c.split_labels;
    if (!c.confusion.empty())
      j["categories"][c.category]["confusion"] = {{"labels", c.labels}, {"truth_x_predicted", c.confusion}};
  }
  return j;
}

}  // namespace graft::label
