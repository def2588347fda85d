#include "core/label/train.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>

#include "core/label/apply.hpp"
#include "core/label/joint.hpp"
#include "core/util/error.hpp"
#include "core/util/timing.hpp"

namespace graft::label {
namespace {

// L(l, l') from how often two labels meet across an edge of a training mesh: 0 on the
// diagonal, 1 for the most frequent pair, growing with the log of rarity, capped at 4 for
// pairs never seen adjacent.
Eigen::MatrixXd compatibility(int K, const std::vector<Example>& examples) {
  Eigen::MatrixXd count = Eigen::MatrixXd::Zero(K, K);
  for (const auto& ex : examples) {
    const auto& g = ex.mesh->graph;
    for (std::size_t k = 0; k < g.arcs.size(); ++k) {
      const int a = ex.labels[g.arcs[k][0]], b = ex.labels[g.arcs[k][1]];
      if (a < 0 || b < 0 || a == b) continue;
      count(a, b) += g.length[k];
      count(b, a) += g.length[k];
    }
  }
  const double mx = count.maxCoeff();
  Eigen::MatrixXd L = Eigen::MatrixXd::Zero(K, K);
  for (int a = 0; a < K; ++a)
    for (int b = 0; b < K; ++b)
      if (a != b) L(a, b) = count(a, b) > 0 ? std::min(4.0, 1.0 + std::log(mx / count(a, b)) / 3.0) : 4.0;
  return L;
}

// `features[i]`, if given, replaces examples[i]->mesh->features (the second stage's features
// with context).
std::vector<GentleBoost> train_classifiers(int K, const std::vector<const Example*>& examples, const TrainOptions& o,
                                           const std::vector<const FeatureMatrix*>& features = {}) {
  auto X_of = [&](std::size_t i) -> const FeatureMatrix& {
    return features.empty() ? examples[i]->mesh->features : *features[i];
  };
  // Training faces: up to max_faces_per_mesh drawn at random from each mesh, weighted by area
  // so that every mesh weighs the same.
  std::mt19937 rng(o.seed);
  std::vector<std::pair<std::size_t, int>> rows;
  std::vector<double> area_weight;
  for (std::size_t e = 0; e < examples.size(); ++e) {
    const Example* ex = examples[e];
    std::vector<int> faces;
    for (int f = 0; f < static_cast<int>(ex->labels.size()); ++f)
      if (ex->labels[f] >= 0) faces.push_back(f);
    std::shuffle(faces.begin(), faces.end(), rng);
    if (static_cast<int>(faces.size()) > o.max_faces_per_mesh) faces.resize(o.max_faces_per_mesh);
    double total = 0;
    for (int f : faces) total += ex->mesh->graph.area[f];
    for (int f : faces) {
      rows.emplace_back(e, f);
      area_weight.push_back(total > 0 ? ex->mesh->graph.area[f] / total : 1.0 / faces.size());
    }
  }
  const int n = static_cast<int>(rows.size());
  const int d = static_cast<int>(X_of(0).cols());
  FeatureMatrix X(n, d);
  std::vector<int> y(n);
  for (int i = 0; i < n; ++i) {
    X.row(i) = X_of(rows[i].first).row(rows[i].second);
    y[i] = examples[rows[i].first]->labels[rows[i].second];
  }
  const BinnedFeatures binned = bin_features(X, o.boost.bins);
  std::vector<GentleBoost> out(K);
  tbb::parallel_for(0, K, [&](int l) {
    // One-vs-all with the two classes given equal total weight (labels like "hand" cover a few
    // percent of the area: unweighted, the classifier would learn "never").
    std::vector<float> yl(n);
    std::vector<double> w(n);
    double pos = 0, neg = 0;
    for (int i = 0; i < n; ++i) {
      yl[i] = y[i] == l ? 1.0f : -1.0f;
      (y[i] == l ? pos : neg) += area_weight[i];
    }
    for (int i = 0; i < n; ++i) {
      const double total = y[i] == l ? pos : neg;
      w[i] = total > 0 ? area_weight[i] / total : 0.0;
    }
    out[l] = GentleBoost::train(binned, yl, std::move(w), o.boost);
  });
  return out;
}

// The classifiers trained on `set`: stage 1 on the features of every mesh; with context (and
// at least two meshes to cross-fit), stage 2 on the features and the context of stage-1
// probabilities, each mesh's from a stage 1 trained on the other folds only, so that they are as
// (over)confident as on a mesh never seen. `second` is empty without context.
struct Stages {
  std::vector<GentleBoost> first, second;
};
Stages train_stages(int K, const std::vector<const Example*>& set, const TrainOptions& o, bool context) {
  Stages s;
  s.first = train_classifiers(K, set, o);
  const int folds = std::min<int>(o.context_folds, static_cast<int>(set.size()));
  if (!context || folds < 2) return s;
  std::vector<FeatureMatrix> augmented(set.size());
  for (int fold = 0; fold < folds; ++fold) {
    std::vector<const Example*> rest;
    for (std::size_t i = 0; i < set.size(); ++i)
      if (static_cast<int>(i) % folds != fold) rest.push_back(set[i]);
    const std::vector<GentleBoost> partial = train_classifiers(K, rest, o);
    for (std::size_t i = 0; i < set.size(); ++i)
      if (static_cast<int>(i) % folds == fold)
        augmented[i] = with_context(*set[i]->mesh, stage_probabilities(partial, set[i]->mesh->features));
  }
  std::vector<const FeatureMatrix*> X;
  for (const auto& a : augmented) X.push_back(&a);
  s.second = train_classifiers(K, set, o, X);
  return s;
}

// A model's unary term from trained stages: with a second stage, stage 1 feeds its context.
void set_stages(Model& m, Stages s) {
  if (s.second.empty()) {
    m.classifiers = std::move(s.first);
    m.stage1.clear();
  } else {
    m.classifiers = std::move(s.second);
    m.stage1 = std::move(s.first);
  }
}

std::vector<AssignmentExample> assignment_examples(const std::vector<const Example*>& examples) {
  std::vector<AssignmentExample> out;
  for (const Example* e : examples) out.push_back({&e->mesh->features, &e->labels});
  return out;
}

// What the search of lambda and mu on the held-out meshes chose: the parameters, their mean
// held-out accuracy and every candidate's, and the classifiers they were chosen with (on the
// classifier-training meshes), with which nu is chosen next.
struct LambdaMu {
  EnergyParams best;
  double score = -1;
  nlohmann::json grid = nlohmann::json::array();
  bool use_context = false;
  Model probe;
};

// Grid search of lambda and mu (Sec. 6: learn the classifiers on 3/4 of the training meshes,
// choose the parameters on the other 1/4). `m` holds the labels, options and compatibilities.
LambdaMu choose_lambda_mu(const Model& m, int K, const std::vector<const Example*>& learn,
                          const std::vector<const Example*>& holdout, const TrainOptions& o) {
  LambdaMu out;
  // The unary terms scored: with context `on` the two stages, `off` stage 1 alone, `choose`
  // both, so that lambda, mu and the stages are chosen together on the held-out meshes.
  const Stages learned = train_stages(K, learn, o, o.context != TrainOptions::Context::off);
  std::vector<Model> probes;  // one stage, and two
  if (learned.second.empty() || o.context != TrainOptions::Context::on) {
    probes.push_back(m);
    set_stages(probes.back(), Stages{learned.first, {}});
  }
  if (!learned.second.empty()) {
    probes.push_back(m);
    set_stages(probes.back(), learned);
  }
  if (o.progress) o.progress(1, 3, "holdout classifiers");
  std::vector<std::vector<Eigen::MatrixXd>> P(probes.size());
  for (std::size_t v = 0; v < probes.size(); ++v)
    for (const Example* e : holdout) P[v].push_back(probabilities(probes[v], *e->mesh));
  struct Candidate {
    std::size_t probe;
    EnergyParams params;
  };
  std::vector<Candidate> cand;
  for (std::size_t v = 0; v < probes.size(); ++v)
    for (double l : o.lambdas)
      for (double mu : o.mus)
        if (!(l <= 0 && mu > 0 && o.lambdas.size() > 1)) cand.push_back({v, {l, mu}});
  std::vector<double> score(cand.size() * holdout.size());
  tbb::parallel_for(std::size_t{0}, score.size(), [&](std::size_t k) {
    const std::size_t c = k / holdout.size(), h = k % holdout.size();
    const std::size_t v = cand[c].probe;
    const LabelResult r = apply(probes[v], *holdout[h]->mesh, P[v][h], cand[c].params);
    score[k] = labeling_accuracy(holdout[h]->mesh->graph.area, holdout[h]->labels, r.labels);
  });
  std::size_t chosen = 0;
  for (std::size_t c = 0; c < cand.size(); ++c) {
    double s = 0;
    for (std::size_t h = 0; h < holdout.size(); ++h) s += score[c * holdout.size() + h];
    s /= holdout.size();
    out.grid.push_back({{"context", !probes[cand[c].probe].stage1.empty()},
                        {"lambda", cand[c].params.lambda},
                        {"mu", cand[c].params.mu},
                        {"accuracy", s}});
    // Ties go to the first candidate: the smaller lambda and mu, and no context.
    if (s > out.score + 1e-9) {
      out.score = s;
      out.best = cand[c].params;
      chosen = cand[c].probe;
    }
  }
  out.use_context = o.context == TrainOptions::Context::on || !probes[chosen].stage1.empty();
  out.probe = std::move(probes[chosen]);
  out.probe.params = out.best;
  return out;
}

// nu for the classifiers and the lambda and mu of `probe` (the paper's two-level search);
// writes its trials and grid into `info`. 0 when no pair could be scored.
double choose_nu(Model& probe, const std::vector<const Example*>& learn, const std::vector<const Example*>& holdout,
                 const TrainOptions& o, nlohmann::json& info) {
  const EnergyParams best = probe.params;
  double chosen_nu = 0.0;
  // nu, with lambda and mu fixed: joint labelings of pairs of held-out meshes (all their
  // pairs, both scored), or with a single held-out mesh, of it with two classifier-training
  // meshes (only the held-out one scored: the other was trained on). The assignment classifier
  // is learned on the classifier-training meshes, like the per-label ones.
  if (o.joint) {
    probe.assignment = train_assignments(o.features, assignment_examples(learn), o.boost, o.assignment, o.seed);
  }
  struct Trial {
    const Example *a, *b;
    LabelResult ra, rb;
    bool score_b;
    std::vector<InterArc> arcs;
  };
  std::vector<Trial> trials;
  if (probe.assignment.trained) {
    auto single = [&](const Example* e) { return apply(probe, *e->mesh, probabilities(probe, *e->mesh), best); };
    if (holdout.size() >= 2) {
      for (std::size_t i = 0; i < holdout.size(); ++i)
        for (std::size_t k = i + 1; k < holdout.size(); ++k)
          trials.push_back({holdout[i], holdout[k], {}, {}, true, {}});
    } else {
      // At most two partners: each costs a joint graph cut per nu.
      for (std::size_t i = 0; i < std::min<std::size_t>(2, learn.size()); ++i)
        trials.push_back({holdout[0], learn[i], {}, {}, false, {}});
    }
    tbb::parallel_for(std::size_t{0}, trials.size(), [&](std::size_t t) {
      Trial& tr = trials[t];
      tr.ra = single(tr.a);
      tr.rb = single(tr.b);
      tr.arcs = inter_mesh_arcs(probe.assignment, tr.a->mesh->features, tr.b->mesh->features);
    });
  }
  nlohmann::json nu_grid = nlohmann::json::array();
  if (!trials.empty()) {
    std::vector<double> nu_score(o.nus.size() * trials.size());
    tbb::parallel_for(std::size_t{0}, nu_score.size(), [&](std::size_t k) {
      const std::size_t c = k / trials.size();
      const Trial& tr = trials[k % trials.size()];
      EnergyParams p = best;
      p.nu = o.nus[c];
      const JointResult j = joint_labeling(probe, *tr.a->mesh, tr.ra, *tr.b->mesh, tr.rb, tr.arcs, p);
      const double sa = labeling_accuracy(tr.a->mesh->graph.area, tr.a->labels, j.a.labels);
      nu_score[k] = tr.score_b ? 0.5 * (sa + labeling_accuracy(tr.b->mesh->graph.area, tr.b->labels, j.b.labels)) : sa;
    });
    double best_nu_score = -1;
    for (std::size_t c = 0; c < o.nus.size(); ++c) {
      double s = 0;
      for (std::size_t t = 0; t < trials.size(); ++t) s += nu_score[c * trials.size() + t];
      s /= trials.size();
      nu_grid.push_back({{"nu", o.nus[c]}, {"accuracy", s}});
      if (s > best_nu_score + 1e-9) {
        best_nu_score = s;
        chosen_nu = o.nus[c];
      }
    }
    info["nu_trials"] = trials.size();
    info["nu_holdout_accuracy"] = best_nu_score;
  }
  info["nu_grid"] = nu_grid;
  return chosen_nu;
}

}  // namespace

Model train(const std::vector<std::string>& names, const std::vector<Example>& examples, const TrainOptions& o) {
  if (examples.empty()) throw InputError("label train: no labeled training mesh");
  if (names.size() < 2) throw InputError("label train: the training meshes have fewer than two labels");
  const auto t0 = std::chrono::steady_clock::now();
  const int K = static_cast<int>(names.size());
  Model m;
  m.labels = names;
  m.features = o.features;
  m.boost = o.boost;
  m.compat = compatibility(K, examples);

  // The energy's parameters are chosen on a held-out part of the training meshes.
  std::vector<const Example*> all;
  for (const auto& e : examples) all.push_back(&e);
  std::vector<const Example*> order = all;
  std::mt19937 rng(o.seed);
  std::shuffle(order.begin(), order.end(), rng);
  const int held =
      order.size() >= 2 ? std::max(1, static_cast<int>(std::lround(o.holdout_fraction * order.size()))) : 0;
  nlohmann::json grid = nlohmann::json::array();
  nlohmann::json grid_info = nlohmann::json::object();
  double best_score = -1;
  bool use_context = o.context != TrainOptions::Context::off;  // without a grid search
  if (held > 0 && held < static_cast<int>(order.size())) {
    const std::vector<const Example*> learn(order.begin() + held, order.end());
    const std::vector<const Example*> holdout(order.begin(), order.begin() + held);
    LambdaMu lm = choose_lambda_mu(m, K, learn, holdout, o);
    m.params = lm.best;
    best_score = lm.score;
    grid = std::move(lm.grid);
    use_context = lm.use_context;
    m.params.nu = choose_nu(lm.probe, learn, holdout, o, grid_info);
    if (o.progress) o.progress(2, 3, "grid search");
  }
  // Final classifiers on every training mesh.
  set_stages(m, train_stages(K, all, o, use_context));
  if (o.joint) m.assignment = train_assignments(o.features, assignment_examples(all), o.boost, o.assignment, o.seed);
  if (o.progress) o.progress(3, 3, "classifiers");
  nlohmann::json meshes = nlohmann::json::array();
  for (const auto& e : examples) meshes.push_back(e.name);
  m.info = {{"training_meshes", meshes},      {"holdout_meshes", held},       {"grid", grid},
            {"holdout_accuracy", best_score}, {"context", !m.stage1.empty()}, {"train_ms", ms_since(t0)}};
  m.info.update(grid_info);
  return m;
}

}  // namespace graft::label
