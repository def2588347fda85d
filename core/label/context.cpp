#include "core/label/context.hpp"

#include <tbb/parallel_for.h>

#include <stdexcept>

namespace graft::label {

constexpr int kRings = SourceGeometry::kRings;

int context_columns(int labels) { return labels * (1 + kRings); }

std::vector<std::string> context_names(const std::vector<std::string>& labels) {
  std::vector<std::string> out;
  for (const auto& l : labels) out.push_back("ctx.self." + l);
  for (int r = 0; r < kRings; ++r)
    for (const auto& l : labels) out.push_back("ctx.r" + std::to_string(r) + "." + l);
  return out;
}

FeatureMatrix context_features(const SourceGeometry& g, const std::vector<double>& area, const Eigen::MatrixXd& P) {
  const int nf = static_cast<int>(P.rows()), K = static_cast<int>(P.cols()), ns = g.sources;
  if (static_cast<int>(g.cell.size()) != nf || static_cast<int>(area.size()) != nf ||
      g.ring.size() != static_cast<std::size_t>(nf) * ns)
    throw std::logic_error("context_features: source geometry of another mesh");
  // The first labeling over each source's cell (its area and mean probabilities).
  Eigen::MatrixXd cell_prob = Eigen::MatrixXd::Zero(ns, K);
  std::vector<double> cell_area(ns, 0.0);
  for (int f = 0; f < nf; ++f) {
    const int c = g.cell[f];
    if (c < 0) continue;
    cell_area[c] += area[f];
    cell_prob.row(c) += area[f] * P.row(f);
  }
  FeatureMatrix C = FeatureMatrix::Zero(nf, context_columns(K));
  tbb::parallel_for(0, nf, [&](int f) {
    double mass[kRings] = {};
    Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(kRings, K);
    const std::uint8_t* ring = g.ring.data() + static_cast<std::size_t>(f) * ns;
    for (int k = 0; k < ns; ++k) {
      if (ring[k] == SourceGeometry::kNoRing || cell_area[k] <= 0) continue;
      mass[ring[k]] += cell_area[k];
      sum.row(ring[k]) += cell_prob.row(k);  // already area-weighted
    }
    for (int l = 0; l < K; ++l) C(f, l) = static_cast<float>(P(f, l));
    for (int r = 0; r < kRings; ++r)
      if (mass[r] > 0)
        for (int l = 0; l < K; ++l) C(f, K * (1 + r) + l) = static_cast<float>(sum(r, l) / mass[r]);
  });
  return C;
}

}  // namespace graft::label
