#include "core/label/gentle_boost.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numeric>

namespace graft::label {

BinnedFeatures bin_features(const FeatureMatrix& X, int bins) {
  bins = std::clamp(bins, 2, 255);
  BinnedFeatures b;
  b.rows = static_cast<int>(X.rows());
  b.cols = static_cast<int>(X.cols());
  b.edges.resize(b.cols);
  b.codes.resize(static_cast<std::size_t>(b.rows) * b.cols);
  tbb::parallel_for(0, b.cols, [&](int j) {
    std::vector<float> v(X.col(j).data(), X.col(j).data() + b.rows);
    std::sort(v.begin(), v.end());
    std::vector<float>& e = b.edges[j];
    for (int k = 1; k < bins && !v.empty(); ++k) {
      const float q = v[std::min<std::size_t>(v.size() - 1, static_cast<std::size_t>(k) * v.size() / bins)];
      if (e.empty() || q > e.back()) e.push_back(q);
    }
    if (!e.empty() && e.back() >= v.back()) e.pop_back();  // the last bin is open-ended
    for (int i = 0; i < b.rows; ++i) {
      const float x = X(i, j);
      b.codes[static_cast<std::size_t>(j) * b.rows + i] =
          static_cast<std::uint8_t>(std::lower_bound(e.begin(), e.end(), x) - e.begin());
    }
  });
  return b;
}

GentleBoost GentleBoost::train(const BinnedFeatures& X, const std::vector<float>& y, std::vector<double> w,
                               const BoostOptions& options) {
  const int n = X.rows;
  std::vector<Stump> stumps;
  if (n == 0) return GentleBoost(stumps);
  double total = std::accumulate(w.begin(), w.end(), 0.0);
  if (total <= 0) {
    w.assign(n, 1.0);
    total = n;
  }
  for (double& x : w) x /= total;
  std::vector<double> sw, swy;
  for (int round = 0; round < options.rounds; ++round) {
    // Best stump: the split that minimizes the weighted squared error sum w (y - f(x))^2, i.e.
    // maximizes Swy_L^2 / Sw_L + Swy_R^2 / Sw_R over features and bin boundaries.
    double best_gain = -1;
    Stump best;
    for (int j = 0; j < X.cols; ++j) {
      const int nb = static_cast<int>(X.edges[j].size()) + 1;
      if (nb < 2) continue;
      sw.assign(nb, 0.0);
      swy.assign(nb, 0.0);
      const std::uint8_t* c = &X.codes[static_cast<std::size_t>(j) * n];
      for (int i = 0; i < n; ++i) {
        sw[c[i]] += w[i];
        swy[c[i]] += w[i] * y[i];
      }
      const double tw = std::accumulate(sw.begin(), sw.end(), 0.0);
      const double twy = std::accumulate(swy.begin(), swy.end(), 0.0);
      double lw = 0, lwy = 0;
      for (int b = 0; b + 1 < nb; ++b) {
        lw += sw[b];
        lwy += swy[b];
        const double rw = tw - lw, rwy = twy - lwy;
        if (lw < 1e-12 || rw < 1e-12) continue;
        const double gain = lwy * lwy / lw + rwy * rwy / rw;
        if (gain > best_gain) {
          best_gain = gain;
          best = {j, X.edges[j][b], static_cast<float>(lwy / lw), static_cast<float>(rwy / rw)};
        }
      }
    }
    if (best_gain < 0) break;  // every feature is constant
    // Bin b of feature j <=> code <= b: find b again from the threshold.
    const auto& e = X.edges[best.feature];
    const int split = static_cast<int>(std::lower_bound(e.begin(), e.end(), best.threshold) - e.begin());
    const std::uint8_t* c = &X.codes[static_cast<std::size_t>(best.feature) * n];
    double sum = 0;
    for (int i = 0; i < n; ++i) {
      const float fx = c[i] <= split ? best.left : best.right;
      w[i] *= std::exp(-static_cast<double>(y[i]) * fx);
      sum += w[i];
    }
    for (double& x : w) x /= sum;
    stumps.push_back(best);
  }
  return GentleBoost(std::move(stumps));
}

double GentleBoost::score(const FeatureMatrix& X, int row) const {
  double F = 0;
  for (const Stump& s : stumps_) F += X(row, s.feature) <= s.threshold ? s.left : s.right;
  return F;
}

}  // namespace graft::label
