#include "core/label/model.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <sstream>

#include "core/label/context.hpp"
#include "core/label/joint.hpp"
#include "core/util/atomic_file.hpp"
#include "core/util/error.hpp"
#include "core/util/json_fields.hpp"
#include "core/util/read_file.hpp"
#include "core/util/text.hpp"
#include "core/util/timing.hpp"

namespace graft::label {
namespace {

// Cost of a crease for the dihedral term: full along convex or flat edges, falling off quickly
// with the fold angle along concave ones (parts meet at concave creases: the minima rule).
double crease(double angle, bool concave) { return concave ? std::exp(-angle / 0.35) : 1.0; }

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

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

Eigen::MatrixXd softmax_scores(const std::vector<GentleBoost>& classifiers, const FeatureMatrix& X) {
  const int n = static_cast<int>(X.rows()), K = static_cast<int>(classifiers.size());
  Eigen::MatrixXd P(n, K);
  tbb::parallel_for(0, n, [&](int i) {
    double mx = -1e300;
    for (int l = 0; l < K; ++l) {
      P(i, l) = 2.0 * classifiers[l].score(X, i);
      mx = std::max(mx, P(i, l));
    }
    double sum = 0;
    for (int l = 0; l < K; ++l) sum += (P(i, l) = std::exp(P(i, l) - mx));
    P.row(i) /= sum;
  });
  return P;
}

// The features followed by the contextual label features of the probabilities `P1`.
FeatureMatrix with_context(const PreparedMesh& mesh, const Eigen::MatrixXd& P1) {
  const FeatureMatrix C = context_features(mesh.sources, mesh.graph.area, P1);
  FeatureMatrix X(mesh.features.rows(), mesh.features.cols() + C.cols());
  X << mesh.features, C;
  return X;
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
        augmented[i] = with_context(*set[i]->mesh, softmax_scores(partial, set[i]->mesh->features));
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

nlohmann::json stumps_json(const GentleBoost& c) {
  nlohmann::json stumps = nlohmann::json::array();
  for (const Stump& s : c.stumps()) stumps.push_back({s.feature, s.threshold, s.left, s.right});
  return stumps;
}

nlohmann::json to_json(const FeatureOptions& f) {
  return {{"scales", f.scales}, {"geodesic_sources", f.geodesic_sources}, {"sdf_rays", f.sdf_rays},
          {"sdf_cone_degrees", f.sdf_cone_degrees}, {"symmetry", f.symmetry}, {"spin", f.spin}};
}

}  // namespace

PreparedMesh prepare(const Surface& surface, const FeatureOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  PreparedMesh p;
  p.surface = surface;
  p.graph = face_graph(surface);
  p.features = face_features(surface, p.graph, options, &p.sources);
  p.feature_ms = ms_since(t0);
  return p;
}

int Model::find(const std::string& name) const {
  const std::string key = label_key(name);
  for (std::size_t i = 0; i < labels.size(); ++i)
    if (label_key(labels[i]) == key) return static_cast<int>(i);
  return -1;
}

Eigen::MatrixXd probabilities(const Model& m, const PreparedMesh& mesh) {
  if (m.stage1.empty()) return softmax_scores(m.classifiers, mesh.features);
  // The two stages' normalized geometric mean, not stage 2 alone. Both are estimates of the same
  // posterior, stage 2 sharper where context helps and sometimes confidently wrong where it
  // misleads; on PSB (3 splits each) stage 2 alone gained on Human, Ant, Bird and Fish but lost
  // 2.7 points on FourLeg and 0.6 on Octopus, the mean kept the gains and most of those losses.
  const Eigen::MatrixXd P1 = softmax_scores(m.stage1, mesh.features);
  const Eigen::MatrixXd P2 = softmax_scores(m.classifiers, with_context(mesh, P1));
  Eigen::MatrixXd P = (P1.array() * P2.array()).sqrt().matrix();
  for (int i = 0; i < P.rows(); ++i) P.row(i) /= std::max(P.row(i).sum(), 1e-300);
  return P;
}

LabelingEnergy labeling_energy(const Model& m, const PreparedMesh& mesh, const Eigen::MatrixXd& P,
                               const EnergyParams& params) {
  const FaceGraph& g = mesh.graph;
  const int n = static_cast<int>(P.rows()), K = static_cast<int>(P.cols());
  const double A = std::max(g.total_area, 1e-300), sqrtA = std::sqrt(A);
  LabelingEnergy E;
  E.unary.resize(n, K);
  for (int i = 0; i < n; ++i)
    for (int l = 0; l < K; ++l) E.unary(i, l) = g.area[i] / A * -std::log(std::max(P(i, l), 1e-6));
  E.arcs = g.arcs;
  E.weight.resize(g.arcs.size());
  for (std::size_t k = 0; k < g.arcs.size(); ++k) {
    const double len = g.length[k] / sqrtA;
    E.weight[k] = params.lambda * len * crease(g.angle[k], g.concave[k]) + params.mu * len;
  }
  E.compat = m.compat;
  return E;
}

LabelResult apply(const Model& m, const PreparedMesh& mesh, const Eigen::MatrixXd& P, const EnergyParams& params) {
  LabelResult r;
  r.prob = P;
  r.unary = unary_labels(-P);
  if (params.lambda <= 0 && params.mu <= 0) {
    r.labels = r.unary;
    return r;
  }
  const LabelingEnergy E = labeling_energy(m, mesh, P, params);
  SwapResult s = alpha_beta_swap(E, r.unary);
  r.labels = std::move(s.labels);
  r.energy = s.energies.back();
  r.sweeps = s.sweeps;
  return r;
}

LabelResult apply(const Model& m, const PreparedMesh& mesh) {
  if (mesh.features.cols() != static_cast<int>(feature_names(m.features).size()))
    throw InputError("the mesh's features do not match the model's feature options");
  return apply(m, mesh, probabilities(m, mesh), m.params);
}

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

  // Grid search of lambda and mu on a held-out part of the training meshes (Sec. 6: learn the
  // classifiers on 3/4, choose the parameters on the other 1/4).
  std::vector<const Example*> all;
  for (const auto& e : examples) all.push_back(&e);
  std::vector<const Example*> order = all;
  std::mt19937 rng(o.seed);
  std::shuffle(order.begin(), order.end(), rng);
  const int held = order.size() >= 2 ? std::max(1, static_cast<int>(std::lround(o.holdout_fraction * order.size()))) : 0;
  nlohmann::json grid = nlohmann::json::array();
  nlohmann::json grid_info = nlohmann::json::object();
  double best_score = -1;
  EnergyParams best;
  bool use_context = o.context != TrainOptions::Context::off;  // without a grid search
  if (held > 0 && held < static_cast<int>(order.size())) {
    const std::vector<const Example*> learn(order.begin() + held, order.end());
    const std::vector<const Example*> holdout(order.begin(), order.begin() + held);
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
      grid.push_back({{"context", !probes[cand[c].probe].stage1.empty()}, {"lambda", cand[c].params.lambda}, {"mu", cand[c].params.mu},
                      {"accuracy", s}});
      // Ties go to the first candidate: the smaller lambda and mu, and no context.
      if (s > best_score + 1e-9) {
        best_score = s;
        best = cand[c].params;
        chosen = cand[c].probe;
      }
    }
    m.params = best;
    use_context = o.context == TrainOptions::Context::on || !probes[chosen].stage1.empty();
    Model& probe = probes[chosen];

    // nu, with lambda and mu fixed: joint labelings of pairs of held-out meshes (all their
    // pairs, both scored), or with a single held-out mesh, of it with two classifier-training
    // meshes (only the held-out one scored: the other was trained on). The assignment classifier
    // is learned on the classifier-training meshes, like the per-label ones.
    probe.params = best;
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
      auto single = [&](const Example* e) {
        return apply(probe, *e->mesh, probabilities(probe, *e->mesh), best);
      };
      if (holdout.size() >= 2) {
        for (std::size_t i = 0; i < holdout.size(); ++i)
          for (std::size_t k = i + 1; k < holdout.size(); ++k) trials.push_back({holdout[i], holdout[k], {}, {}, true, {}});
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
          m.params.nu = o.nus[c];
        }
      }
      grid_info["nu_trials"] = trials.size();
      grid_info["nu_holdout_accuracy"] = best_nu_score;
    }
    grid_info["nu_grid"] = nu_grid;
    if (o.progress) o.progress(2, 3, "grid search");
  }
  // Final classifiers on every training mesh.
  set_stages(m, train_stages(K, all, o, use_context));
  if (o.joint) m.assignment = train_assignments(o.features, assignment_examples(all), o.boost, o.assignment, o.seed);
  if (o.progress) o.progress(3, 3, "classifiers");
  nlohmann::json meshes = nlohmann::json::array();
  for (const auto& e : examples) meshes.push_back(e.name);
  m.info = {{"training_meshes", meshes}, {"holdout_meshes", held}, {"grid", grid},
            {"holdout_accuracy", best_score}, {"context", !m.stage1.empty()}, {"train_ms", ms_since(t0)}};
  m.info.update(grid_info);
  return m;
}

void save_model(const Model& m, const fs::path& path) {
  nlohmann::json j;
  j["format"] = kModelFormat;
  j["version"] = kModelVersion;
  j["labels"] = m.labels;
  j["features"] = to_json(m.features);
  j["feature_names"] = feature_names(m.features);
  j["boost"] = {{"rounds", m.boost.rounds}, {"bins", m.boost.bins}};
  j["energy"] = {{"lambda", m.params.lambda}, {"mu", m.params.mu}, {"nu", m.params.nu}};
  nlohmann::json compat = nlohmann::json::array();
  for (int a = 0; a < m.compat.rows(); ++a) {
    std::vector<double> row(m.compat.cols());
    for (int b = 0; b < m.compat.cols(); ++b) row[b] = m.compat(a, b);
    compat.push_back(row);
  }
  j["compat"] = compat;
  nlohmann::json cls = nlohmann::json::array();
  for (const auto& c : m.classifiers) cls.push_back(stumps_json(c));
  j["classifiers"] = cls;
  if (m.stage1.empty()) {
    j["context"] = nullptr;
  } else {
    nlohmann::json first = nlohmann::json::array();
    for (const auto& c : m.stage1) first.push_back(stumps_json(c));
    j["context"] = {{"stage1", first}, {"names", context_names(m.labels)}};
  }
  // The feature pairing (null when it could not be trained: fewer than two training meshes).
  const AssignmentModel& a = m.assignment;
  if (a.trained) {
    nlohmann::json desc = nlohmann::json::array();
    for (const Descriptor& d : a.descriptors) desc.push_back({d.name, d.begin, d.end});
    j["assignment"] = {{"descriptors", desc}, {"scale", a.scale}, {"candidates", a.options.candidates},
                       {"keep", a.options.keep}, {"max_faces", a.options.max_faces},
                       {"classifier", stumps_json(a.classifier)}};
  } else {
    j["assignment"] = nullptr;
  }
  j["info"] = m.info;
  write_text_atomically(path, j.dump() + "\n");
}

namespace {

// Every number of a model file is checked against the range training can produce (or that
// labeling can afford) before it sizes anything: a hostile `sdf_rays` of 10^8 would otherwise
// allocate gigabytes, a negative `bins` or `geodesic_sources` run on with nonsense.
namespace jf = json_fields;

std::vector<std::string> label_list(const nlohmann::json& v, const std::string& name) {
  std::vector<std::string> out;
  for (const auto& x : jf::array(v, name)) {
    const std::string n = jf::text(x, name + "[" + std::to_string(out.size()) + "]");
    if (n.empty() || !is_printable_utf8(n)) {
      throw InputError(name + "[" + std::to_string(out.size()) + "] = '" + quote_excerpt(n) +
                       "' is not a label name (empty, or not printable UTF-8)");
    }
    out.push_back(n);
  }
  return out;
}

float stump_value(const nlohmann::json& v, const std::string& name) {
  return static_cast<float>(jf::number(v, name, -std::numeric_limits<float>::max(), std::numeric_limits<float>::max()));
}

GentleBoost checked_stumps(const nlohmann::json& c, int features, const std::string& name) {
  std::vector<Stump> stumps;
  for (const auto& s : jf::array(c, name)) {
    const std::string at = name + "[" + std::to_string(stumps.size()) + "]";
    if (!s.is_array() || s.size() != 4) throw InputError(at + " is not a stump [feature, threshold, left, right]");
    Stump st;
    st.feature = static_cast<int>(jf::integer(s[0], at + ".feature", 0, features - 1));
    st.threshold = stump_value(s[1], at + ".threshold");
    st.left = stump_value(s[2], at + ".left");
    st.right = stump_value(s[3], at + ".right");
    stumps.push_back(st);
  }
  return GentleBoost(std::move(stumps));
}

void parse_model(const nlohmann::json& j, int version, Model& m) {
  m.labels = label_list(jf::member(j, "labels", "labels"), "labels");
  if (m.labels.size() < 2) throw InputError("labels has " + std::to_string(m.labels.size()) + " names (at least 2 needed)");
  for (std::size_t a = 0; a < m.labels.size(); ++a)
    for (std::size_t b = 0; b < a; ++b)
      if (label_key(m.labels[a]) == label_key(m.labels[b])) throw InputError("labels names '" + m.labels[a] + "' twice");
  const auto& f = jf::member(j, "features", "features");
  m.features.scales.clear();
  for (const auto& x : jf::array(jf::member(f, "scales", "features.scales"), "features.scales")) {
    m.features.scales.push_back(jf::number(x, "features.scales[" + std::to_string(m.features.scales.size()) + "]", 1e-6, 10.0));
  }
  if (m.features.scales.empty() || m.features.scales.size() > 16) {
    throw InputError("features.scales has " + std::to_string(m.features.scales.size()) + " values (1 to 16 allowed)");
  }
  m.features.geodesic_sources = jf::integer_field(f, "geodesic_sources", "features.geodesic_sources", 1, 1024);
  m.features.sdf_rays = jf::integer_field(f, "sdf_rays", "features.sdf_rays", 1, 1024);
  m.features.sdf_cone_degrees = jf::number_field(f, "sdf_cone_degrees", "features.sdf_cone_degrees", 1.0, 180.0);
  // Versions 1 and 2 were saved before the symmetry columns; version 3 always says.
  m.features.symmetry = version >= 3 ? jf::boolean(jf::member(f, "symmetry", "features.symmetry"), "features.symmetry")
                                     : f.contains("symmetry") && jf::boolean(f["symmetry"], "features.symmetry");
  // Likewise the spin images before version 5.
  m.features.spin = version >= 5 ? jf::boolean(jf::member(f, "spin", "features.spin"), "features.spin")
                                 : f.contains("spin") && jf::boolean(f["spin"], "features.spin");
  const std::vector<std::string> names = feature_names(m.features);
  // The columns the classifiers were trained on, written beside the options that make them: a
  // list that differs means the file was edited or its options do not belong to it.
  if (j.contains("feature_names") && j["feature_names"] != nlohmann::json(names)) {
    throw InputError("feature_names (" + std::to_string(j["feature_names"].is_array() ? j["feature_names"].size() : 0) +
                     " columns) do not match the feature options (" + std::to_string(names.size()) + " columns)");
  }
  const auto& boost = jf::member(j, "boost", "boost");
  m.boost.rounds = jf::integer_field(boost, "rounds", "boost.rounds", 1, 100000);
  m.boost.bins = jf::integer_field(boost, "bins", "boost.bins", 2, 255);
  const auto& energy = jf::member(j, "energy", "energy");
  m.params.lambda = jf::number_field(energy, "lambda", "energy.lambda", 0.0, 1e6);
  m.params.mu = jf::number_field(energy, "mu", "energy.mu", 0.0, 1e6);
  if (version >= 2) m.params.nu = jf::number_field(energy, "nu", "energy.nu", 0.0, 1e6);
  const int K = static_cast<int>(m.labels.size());
  const auto& compat = jf::array(jf::member(j, "compat", "compat"), "compat");
  if (static_cast<int>(compat.size()) != K) throw InputError("compat is not labels x labels");
  m.compat.resize(K, K);
  for (int a = 0; a < K; ++a) {
    if (!compat[a].is_array() || static_cast<int>(compat[a].size()) != K) throw InputError("compat is not labels x labels");
    for (int b = 0; b < K; ++b) {
      m.compat(a, b) = jf::number(compat[a][b], "compat[" + std::to_string(a) + "][" + std::to_string(b) + "]", 0.0, 1e6);
    }
  }
  // Training makes L symmetric with a zero diagonal; the graph cut's expansion moves rely on it.
  for (int a = 0; a < K; ++a) {
    if (m.compat(a, a) != 0) throw InputError("compat[" + std::to_string(a) + "][" + std::to_string(a) + "] is not 0");
    for (int b = 0; b < a; ++b) {
      if (m.compat(a, b) != m.compat(b, a)) {
        throw InputError("compat is not symmetric (compat[" + std::to_string(a) + "][" + std::to_string(b) + "])");
      }
    }
  }
  const auto& cls = jf::array(jf::member(j, "classifiers", "classifiers"), "classifiers");
  if (static_cast<int>(cls.size()) != K) throw InputError("one classifier per label expected");
  const int d = static_cast<int>(names.size());
  // Version 4 always says whether the model has context; older ones never do.
  if (version >= 4 && !jf::member(j, "context", "context").is_null()) {
    const auto& first = jf::array(jf::member(j["context"], "stage1", "context.stage1"), "context.stage1");
    if (static_cast<int>(first.size()) != K) throw InputError("one first-stage classifier per label expected");
    for (const auto& c : first) {
      m.stage1.push_back(checked_stumps(c, d, "context.stage1[" + std::to_string(m.stage1.size()) + "]"));
    }
  }
  const int d2 = m.stage1.empty() ? d : d + context_columns(K);
  for (const auto& c : cls) m.classifiers.push_back(checked_stumps(c, d2, "classifiers[" + std::to_string(m.classifiers.size()) + "]"));
  m.assignment.descriptors = descriptors(m.features);
  m.assignment.scale.assign(d, 1.0f);
  if (version >= 2 && !jf::member(j, "assignment", "assignment").is_null()) {
    const auto& a = j["assignment"];
    AssignmentModel& am = m.assignment;
    const auto& desc = jf::array(jf::member(a, "descriptors", "assignment.descriptors"), "assignment.descriptors");
    if (desc.size() != am.descriptors.size()) throw InputError("assignment descriptors do not match the features");
    for (std::size_t k = 0; k < desc.size(); ++k) {
      const nlohmann::json want = {am.descriptors[k].name, am.descriptors[k].begin, am.descriptors[k].end};
      if (desc[k] != want) throw InputError("assignment descriptor " + jf::describe(desc[k]) + " does not match the features");
    }
    const auto& scale = jf::array(jf::member(a, "scale", "assignment.scale"), "assignment.scale");
    if (static_cast<int>(scale.size()) != d) throw InputError("assignment scale is not one per feature");
    am.scale.clear();
    for (const auto& x : scale) {
      const double v = jf::number(x, "assignment.scale[" + std::to_string(am.scale.size()) + "]", 0.0, 1e30);
      if (!(v > 0)) throw InputError("assignment scale has a value <= 0");
      am.scale.push_back(static_cast<float>(v));
    }
    am.options.candidates = jf::integer_field(a, "candidates", "assignment.candidates", 1, 1000);
    am.options.keep = jf::number_field(a, "keep", "assignment.keep", 0.0, 1.0);
    am.options.max_faces = jf::integer_field(a, "max_faces", "assignment.max_faces", 1, 10000000);
    am.classifier = checked_stumps(jf::member(a, "classifier", "assignment.classifier"),
                                   static_cast<int>(am.descriptors.size()), "assignment.classifier");
    am.trained = true;
  }
  if (j.contains("info")) m.info = j["info"];
}

}  // namespace

Model load_model(const fs::path& path) {
  const std::string text = read_regular_file(path);
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const std::exception&) {
    throw InputError(path.string() + ": not a labeling model (not valid JSON; the file is corrupt or of another kind)");
  }
  if (!j.is_object() || !j.contains("format") || j["format"] != kModelFormat)
    throw InputError(path.string() + ": not a labeling model (no \"format\": \"" + kModelFormat + "\")");
  // Version 1 (before the assignment classifier) still labels single meshes.
  const int version = j.contains("version") && j["version"].is_number_integer() && j["version"] >= 1 &&
                              j["version"] <= kModelVersion
                          ? j["version"].get<int>()
                          : -1;
  if (version < 1)
    throw InputError(path.string() + ": labeling model version " +
                     (j.contains("version") ? jf::describe(j["version"]) : "?") +
                     " is not supported (this graft reads versions 1 to " + std::to_string(kModelVersion) +
                     "); train the model again");
  Model m;
  try {
    parse_model(j, version, m);
  } catch (const InputError& e) {
    throw InputError(path.string() + ": corrupt labeling model: " + e.what());
  } catch (const nlohmann::json::exception&) {
    // parse_model checks every type it reads; this is only a net, without the library's text.
    throw InputError(path.string() + ": corrupt labeling model (a field of an unexpected type)");
  }
  return m;
}

std::vector<int> model_labels_of(const Model& m, const Labels& labels, const std::string& origin) {
  std::vector<int> map(labels.names.size(), -1);
  std::vector<std::string> missing;
  std::set<int> used(labels.face.begin(), labels.face.end());
  for (std::size_t i = 0; i < labels.names.size(); ++i) {
    map[i] = m.find(labels.names[i]);
    if (map[i] < 0 && used.count(static_cast<int>(i))) missing.push_back(labels.names[i]);
  }
  if (!missing.empty())
    throw InputError(origin + ": the model was trained for other labels: it lacks " + join(missing) +
                     " (model labels: " + join(m.labels) + ")");
  std::vector<int> out(labels.face.size(), -1);
  for (std::size_t f = 0; f < labels.face.size(); ++f)
    out[f] = labels.face[f] >= 0 ? map[labels.face[f]] : -1;
  return out;
}

Labels to_labels(const Model& m, const std::vector<int>& face) {
  Labels l;
  l.names = m.labels;
  l.face = face;
  return l;
}

double labeling_accuracy(const std::vector<double>& area, const std::vector<int>& truth, const std::vector<int>& pred) {
  double good = 0, total = 0;
  for (std::size_t f = 0; f < truth.size(); ++f) {
    if (truth[f] < 0) continue;
    total += area[f];
    if (pred[f] == truth[f]) good += area[f];
  }
  return total > 0 ? good / total : 0.0;
}

double pair_accuracy(const std::vector<double>& as, const std::vector<int>& ts, const std::vector<int>& ps,
                     const std::vector<double>& at, const std::vector<int>& tt, const std::vector<int>& pt) {
  // Face pairs agree when (same predicted label) == (same true label); with the area of each
  // (predicted, true) cell of both meshes this is a sum over cell pairs, not face pairs.
  auto cells = [](const std::vector<double>& a, const std::vector<int>& t, const std::vector<int>& p) {
    std::map<std::pair<int, int>, double> c;
    for (std::size_t f = 0; f < t.size(); ++f)
      if (t[f] >= 0) c[{p[f], t[f]}] += a[f];
    return c;
  };
  const auto cs = cells(as, ts, ps), ct = cells(at, tt, pt);
  double good = 0, total = 0;
  for (const auto& [ks, ws] : cs) {
    for (const auto& [kt, wt] : ct) {
      total += ws * wt;
      if ((ks.first == kt.first) == (ks.second == kt.second)) good += ws * wt;
    }
  }
  return total > 0 ? good / total : 0.0;
}

}  // namespace graft::label
