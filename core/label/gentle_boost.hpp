#pragma once
// GentleBoost (Friedman, Hastie and Tibshirani 2000) on regression stumps: the per-label
// classifier of van Kaick et al. 2011, Sec. 4.
//
// Written here rather than taken from OpenCV's cv::ml::Boost (GENTLE): that would add a large
// dependency (libopencv-ml-dev, not installed) for a short file, and our own version quantizes
// every feature once into shared bins, so that the one-vs-all classifiers of all labels train
// in parallel over the same binned matrix (docs/LABELING.md says how long training takes).
#include <cstdint>
#include <vector>

#include "core/label/features.hpp"

namespace graft::label {

struct BoostOptions {
  int rounds = 250;  // weak learners (stumps) per classifier
  int bins = 64;     // quantile bins per feature for the threshold search (at most 255)
};

// x[feature] <= threshold ? left : right
struct Stump {
  int feature = 0;
  float threshold = 0.0f;
  float left = 0.0f, right = 0.0f;
};

// Features quantized to per-feature quantile bins: a code c means edges[c-1] < x <= edges[c].
struct BinnedFeatures {
  std::vector<std::vector<float>> edges;  // per feature, ascending, at most bins-1 values
  std::vector<std::uint8_t> codes;        // column-major, rows x features
  int rows = 0, cols = 0;

  std::uint8_t code(int row, int feature) const { return codes[static_cast<std::size_t>(feature) * rows + row]; }
};
BinnedFeatures bin_features(const FeatureMatrix& X, int bins);

class GentleBoost {
 public:
  GentleBoost() = default;
  explicit GentleBoost(std::vector<Stump> stumps) : stumps_(std::move(stumps)) {}

  // y[i] in {-1, +1}; weight[i] >= 0 (e.g. face area, balanced between the classes).
  static GentleBoost train(const BinnedFeatures& X, const std::vector<float>& y, std::vector<double> weight,
                           const BoostOptions& options = {});

  // F(x): about half the log-odds of the positive class.
  double score(const FeatureMatrix& X, int row) const;
  const std::vector<Stump>& stumps() const { return stumps_; }

 private:
  std::vector<Stump> stumps_;
};

}  // namespace graft::label
