#include "core/label/joint.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <queue>

namespace graft::label {
namespace {

std::vector<int> evenly(int n, int most) {
  std::vector<int> out;
  const int step = std::max(1, (n + most - 1) / std::max(1, most));
  for (int i = 0; i < n; i += step) out.push_back(i);
  return out;
}

}  // namespace

JointResult label_pair(const Model& m, const PreparedMesh& A, const PreparedMesh& B, const JointOptions& o) {
  const int na = A.surface.num_faces(), nb = B.surface.num_faces();
  const Eigen::MatrixXd Pa = probabilities(m, A.features), Pb = probabilities(m, B.features);
  const LabelingEnergy Ea = labeling_energy(m, A, Pa, m.params), Eb = labeling_energy(m, B, Pb, m.params);
  const int K = static_cast<int>(m.labels.size());

  // Standardized descriptors of both meshes.
  const int d = static_cast<int>(A.features.cols());
  Eigen::MatrixXf all(na + nb, d);
  all << A.features, B.features;
  const Eigen::RowVectorXf mean = all.colwise().mean();
  Eigen::RowVectorXf sd = ((all.rowwise() - mean).array().square().colwise().mean()).sqrt();
  for (int j = 0; j < d; ++j) sd[j] = sd[j] > 1e-12f ? sd[j] : 1.0f;
  auto z = [&](const FeatureMatrix& X, int i) { return ((X.row(i) - mean).array() / sd.array()).matrix(); };
  const std::vector<int> sa = evenly(na, o.max_faces), sb = evenly(nb, o.max_faces);
  Eigen::MatrixXf Zb(sb.size(), d);
  for (std::size_t k = 0; k < sb.size(); ++k) Zb.row(k) = z(B.features, sb[k]);

  // k nearest faces of B for every sampled face of A.
  struct Cand { int i, j; float d2; };
  std::vector<Cand> cand(sa.size() * o.candidates, Cand{-1, -1, 0});
  tbb::parallel_for(std::size_t{0}, sa.size(), [&](std::size_t k) {
    const Eigen::RowVectorXf za = z(A.features, sa[k]);
    std::priority_queue<std::pair<float, int>> best;
    for (int q = 0; q < static_cast<int>(sb.size()); ++q) {
      const float dist = (Zb.row(q) - za).squaredNorm();
      if (static_cast<int>(best.size()) < o.candidates) best.emplace(dist, q);
      else if (dist < best.top().first) {
        best.pop();
        best.emplace(dist, q);
      }
    }
    for (int c = 0; !best.empty(); ++c, best.pop())
      cand[k * o.candidates + c] = {sa[k], sb[best.top().second], best.top().first};
  });
  cand.erase(std::remove_if(cand.begin(), cand.end(), [](const Cand& c) { return c.i < 0; }), cand.end());
  std::sort(cand.begin(), cand.end(), [](const Cand& x, const Cand& y) { return x.d2 < y.d2; });
  if (cand.empty()) return {apply(m, A, Pa, m.params), apply(m, B, Pb, m.params), 0};
  const float median = std::max(1e-12f, cand[cand.size() / 2].d2);
  cand.resize(std::max<std::size_t>(1, static_cast<std::size_t>(o.keep * cand.size())));

  // One energy over both meshes: A's faces first, then B's.
  LabelingEnergy E;
  E.unary.resize(na + nb, K);
  E.unary << Ea.unary, Eb.unary;
  E.compat = m.compat;
  E.arcs = Ea.arcs;
  E.weight = Ea.weight;
  for (std::size_t k = 0; k < Eb.arcs.size(); ++k) {
    E.arcs.push_back({Eb.arcs[k][0] + na, Eb.arcs[k][1] + na});
    E.weight.push_back(Eb.weight[k]);
  }
  for (const Cand& c : cand) {
    E.arcs.push_back({c.i, c.j + na});
    E.weight.push_back(o.nu / cand.size() * std::exp(-c.d2 / median));
  }
  std::vector<int> init = unary_labels(E.unary);
  const SwapResult s = alpha_beta_swap(E, init);
  JointResult r;
  r.inter_arcs = static_cast<int>(cand.size());
  r.a.prob = Pa;
  r.b.prob = Pb;
  r.a.unary.assign(init.begin(), init.begin() + na);
  r.b.unary.assign(init.begin() + na, init.end());
  r.a.labels.assign(s.labels.begin(), s.labels.begin() + na);
  r.b.labels.assign(s.labels.begin() + na, s.labels.end());
  r.a.energy = r.b.energy = s.energies.back();
  r.a.sweeps = r.b.sweeps = s.sweeps;
  return r;
}

}  // namespace graft::label
