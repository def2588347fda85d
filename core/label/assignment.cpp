#include "core/label/assignment.hpp"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "core/util/error.hpp"

namespace graft::label {
namespace {

using RowMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// The descriptor of a feature name: its kind (up to the first '.' or '/') and its scale suffix.
std::string descriptor_of(const std::string& name) {
  const auto at = name.find('@');
  const std::string kind = name.substr(0, std::min(name.find_first_of("./"), at));
  return at == std::string::npos ? kind : kind + name.substr(at);
}

RowMatrix standardized(const FeatureMatrix& X, const std::vector<int>& rows, const std::vector<float>& scale) {
  RowMatrix Z(rows.size(), X.cols());
  for (std::size_t r = 0; r < rows.size(); ++r)
    for (int c = 0; c < X.cols(); ++c) Z(static_cast<Eigen::Index>(r), c) = X(rows[r], c) / scale[c];
  return Z;
}

}  // namespace

std::vector<Descriptor> descriptors(const FeatureOptions& options) {
  const std::vector<std::string> names = feature_names(options);
  std::vector<Descriptor> out;
  for (int c = 0; c < static_cast<int>(names.size()); ++c) {
    const std::string d = descriptor_of(names[c]);
    if (out.empty() || out.back().name != d) out.push_back({d, c, c});
    out.back().end = c + 1;
  }
  return out;
}

std::vector<int> evenly_spaced(int n, int most) {
  std::vector<int> out;
  const int step = std::max(1, (n + most - 1) / std::max(1, most));
  for (int i = 0; i < n; i += step) out.push_back(i);
  return out;
}

Candidates candidate_assignments(const AssignmentModel& m, const FeatureMatrix& S, const std::vector<int>& faces_s,
                                 const FeatureMatrix& T, const std::vector<int>& faces_t) {
  const int G = static_cast<int>(m.descriptors.size());
  const int nt = static_cast<int>(faces_t.size());
  const int k = std::min(m.options.candidates, nt);
  Candidates out;
  out.distance.resize(0, G);
  if (k <= 0 || faces_s.empty() || G == 0) return out;
  const RowMatrix Zs = standardized(S, faces_s, m.scale), Zt = standardized(T, faces_t, m.scale);
  // Squared distances per descriptor, descriptor-major: d2[g * nt + q].
  struct Scratch {
    std::vector<float> d2;
    std::vector<int> idx, chosen;
  };
  tbb::enumerable_thread_specific<Scratch> scratch;
  std::vector<std::vector<int>> chosen(faces_s.size());
  std::vector<std::vector<float>> dist(faces_s.size());
  tbb::parallel_for(std::size_t{0}, faces_s.size(), [&](std::size_t p) {
    Scratch& sc = scratch.local();
    sc.d2.assign(static_cast<std::size_t>(G) * nt, 0.0f);
    const float* zs = Zs.row(static_cast<Eigen::Index>(p)).data();
    for (int q = 0; q < nt; ++q) {
      const float* zt = Zt.row(q).data();
      for (int g = 0; g < G; ++g) {
        float acc = 0;
        for (int c = m.descriptors[g].begin; c < m.descriptors[g].end; ++c) acc += (zt[c] - zs[c]) * (zt[c] - zs[c]);
        sc.d2[static_cast<std::size_t>(g) * nt + q] = acc;
      }
    }
    sc.chosen.clear();
    sc.idx.resize(nt);
    for (int g = 0; g < G; ++g) {
      const float* dg = &sc.d2[static_cast<std::size_t>(g) * nt];
      std::iota(sc.idx.begin(), sc.idx.end(), 0);
      std::nth_element(sc.idx.begin(), sc.idx.begin() + (k - 1), sc.idx.end(),
                       [&](int a, int b) { return dg[a] < dg[b] || (dg[a] == dg[b] && a < b); });
      sc.chosen.insert(sc.chosen.end(), sc.idx.begin(), sc.idx.begin() + k);
    }
    std::sort(sc.chosen.begin(), sc.chosen.end());
    sc.chosen.erase(std::unique(sc.chosen.begin(), sc.chosen.end()), sc.chosen.end());
    chosen[p] = sc.chosen;
    auto& dv = dist[p];
    dv.resize(sc.chosen.size() * G);
    for (std::size_t r = 0; r < sc.chosen.size(); ++r)
      for (int g = 0; g < G; ++g) {
        const int dims = m.descriptors[g].end - m.descriptors[g].begin;
        dv[r * G + g] = std::sqrt(sc.d2[static_cast<std::size_t>(g) * nt + sc.chosen[r]] / dims);
      }
  });
  std::size_t total = 0;
  for (const auto& c : chosen) total += c.size();
  out.pairs.reserve(total);
  out.distance.resize(static_cast<Eigen::Index>(total), G);
  std::size_t row = 0;
  for (std::size_t p = 0; p < faces_s.size(); ++p)
    for (std::size_t r = 0; r < chosen[p].size(); ++r, ++row) {
      out.pairs.push_back({faces_s[p], faces_t[chosen[p][r]]});
      for (int g = 0; g < G; ++g) out.distance(static_cast<Eigen::Index>(row), g) = dist[p][r * G + g];
    }
  return out;
}

AssignmentModel train_assignments(const FeatureOptions& features, const std::vector<AssignmentExample>& ex,
                                  const BoostOptions& boost, const AssignmentOptions& o, unsigned seed) {
  AssignmentModel m;
  m.descriptors = descriptors(features);
  m.options = o;
  const int d = static_cast<int>(feature_names(features).size());
  m.scale.assign(d, 1.0f);
  if (ex.size() < 2) return m;
  // Column scales over every training face: each descriptor's columns weigh alike in its distance.
  {
    std::vector<double> sum(d, 0.0), sum2(d, 0.0);
    double n = 0;
    for (const auto& e : ex) {
      const FeatureMatrix& X = *e.features;
      for (int c = 0; c < d; ++c) {
        sum[c] += X.col(c).cast<double>().sum();
        sum2[c] += X.col(c).cast<double>().squaredNorm();
      }
      n += static_cast<double>(X.rows());
    }
    for (int c = 0; c < d; ++c) {
      const double var = sum2[c] / n - (sum[c] / n) * (sum[c] / n);
      m.scale[c] = var > 1e-24 ? static_cast<float>(std::sqrt(var)) : 1.0f;
    }
  }
  std::vector<std::array<int, 2>> pairs;
  for (int a = 0; a < static_cast<int>(ex.size()); ++a)
    for (int b = 0; b < static_cast<int>(ex.size()); ++b)
      if (a != b) pairs.push_back({a, b});
  std::mt19937 rng(seed);
  std::shuffle(pairs.begin(), pairs.end(), rng);
  if (static_cast<int>(pairs.size()) > o.max_pairs) pairs.resize(o.max_pairs);
  const int G = static_cast<int>(m.descriptors.size());
  // Faces of S per pair so that all pairs give about training_rows candidates (each face has at
  // most G k of them, fewer where descriptors agree).
  const int per_pair = std::max(
      16, o.training_rows / std::max<int>(1, static_cast<int>(pairs.size())) / std::max(1, G * o.candidates / 2));
  std::vector<std::vector<float>> rows;  // per pair: its candidates' distances, row-major
  std::vector<std::vector<float>> ys;
  for (const auto& [a, b] : pairs) {
    const auto& la = *ex[a].labels;
    const auto& lb = *ex[b].labels;
    std::vector<int> fs;
    for (int f = 0; f < static_cast<int>(la.size()); ++f)
      if (la[f] >= 0) fs.push_back(f);
    std::shuffle(fs.begin(), fs.end(), rng);
    if (static_cast<int>(fs.size()) > per_pair) fs.resize(per_pair);
    const std::vector<int> ft = evenly_spaced(static_cast<int>(lb.size()), o.max_faces);
    const Candidates c = candidate_assignments(m, *ex[a].features, fs, *ex[b].features, ft);
    std::vector<float> r, y;
    for (std::size_t k = 0; k < c.pairs.size(); ++k) {
      const int lt = lb[c.pairs[k][1]];
      if (lt < 0) continue;
      for (int g = 0; g < G; ++g) r.push_back(c.distance(static_cast<Eigen::Index>(k), g));
      y.push_back(la[c.pairs[k][0]] == lt ? 1.0f : -1.0f);
    }
    rows.push_back(std::move(r));
    ys.push_back(std::move(y));
  }
  std::size_t n = 0;
  for (const auto& y : ys) n += y.size();
  if (n == 0) return m;
  FeatureMatrix X(static_cast<Eigen::Index>(n), G);
  std::vector<float> y(n);
  std::vector<double> w(n);
  std::size_t i = 0;
  double pos = 0, neg = 0;
  for (std::size_t p = 0; p < ys.size(); ++p)
    for (std::size_t k = 0; k < ys[p].size(); ++k, ++i) {
      for (int g = 0; g < G; ++g) X(static_cast<Eigen::Index>(i), g) = rows[p][k * G + g];
      y[i] = ys[p][k];
      w[i] = 1.0 / static_cast<double>(ys[p].size());  // every mesh pair weighs the same
      (y[i] > 0 ? pos : neg) += w[i];
    }
  if (pos <= 0 || neg <= 0) return m;                                // nothing to tell apart
  for (std::size_t k = 0; k < n; ++k) w[k] /= y[k] > 0 ? pos : neg;  // true and false weigh alike
  m.classifier = GentleBoost::train(bin_features(X, boost.bins), y, std::move(w), boost);
  m.trained = true;
  return m;
}

std::vector<InterArc> inter_mesh_arcs(const AssignmentModel& m, const FeatureMatrix& S, const FeatureMatrix& T) {
  if (!m.trained)
    throw InputError(
        "the labeling model has no assignment classifier for joint labeling (it was trained on fewer "
        "than two meshes, or by an older graft: model version 1); train it again");
  const Candidates c = candidate_assignments(m, S, evenly_spaced(static_cast<int>(S.rows()), m.options.max_faces), T,
                                             evenly_spaced(static_cast<int>(T.rows()), m.options.max_faces));
  const std::size_t n = c.pairs.size();
  std::vector<double> F(n);
  tbb::parallel_for(std::size_t{0}, n,
                    [&](std::size_t k) { F[k] = m.classifier.score(c.distance, static_cast<int>(k)); });
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  const std::size_t keep = n == 0 ? 0 : std::max<std::size_t>(1, static_cast<std::size_t>(m.options.keep * n));
  std::partial_sort(order.begin(), order.begin() + keep, order.end(),
                    [&](std::size_t a, std::size_t b) { return F[a] > F[b] || (F[a] == F[b] && a < b); });
  std::vector<InterArc> out(keep);
  for (std::size_t k = 0; k < keep; ++k) {
    const std::size_t r = order[k];
    out[k] = {c.pairs[r][0], c.pairs[r][1], 1.0 / (1.0 + std::exp(-2.0 * F[r]))};
  }
  return out;
}

}  // namespace graft::label
