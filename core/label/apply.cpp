#include "core/label/apply.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "core/label/context.hpp"
#include "core/util/error.hpp"

namespace graft::label {

Eigen::MatrixXd stage_probabilities(const std::vector<GentleBoost>& classifiers, const FeatureMatrix& X) {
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

FeatureMatrix with_context(const PreparedMesh& mesh, const Eigen::MatrixXd& P1) {
  const FeatureMatrix C = context_features(mesh.sources, mesh.graph.area, P1);
  FeatureMatrix X(mesh.features.rows(), mesh.features.cols() + C.cols());
  X << mesh.features, C;
  return X;
}

Eigen::MatrixXd probabilities(const Model& m, const PreparedMesh& mesh) {
  if (m.stage1.empty()) return stage_probabilities(m.classifiers, mesh.features);
  // The two stages' normalized geometric mean, not stage 2 alone. Both are estimates of the same
  // posterior, stage 2 sharper where context helps and sometimes confidently wrong where it
  // misleads; on PSB, stage 2 alone gained in some categories and lost in others, and the mean
  // kept the gains and most of the losses (docs/LABELING.md has the table).
  const Eigen::MatrixXd P1 = stage_probabilities(m.stage1, mesh.features);
  const Eigen::MatrixXd P2 = stage_probabilities(m.classifiers, with_context(mesh, P1));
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
    E.weight[k] = params.lambda * len * crease_weight(g.angle[k], g.concave[k]) + params.mu * len;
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
