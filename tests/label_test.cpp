// core/label: features, GentleBoost, alpha-beta swap, model files, accuracy (seed 000).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/label/evaluate.hpp"
#include "core/label/model.hpp"
#include "core/util/error.hpp"
#include "tests/support/test_support.hpp"

namespace graft::label {
namespace {

// A lopsided creature: a thin "head" on top of a fat "body", with a "tip" on the head, so that
// intrinsic features (thickness, geodesic context) tell the parts apart. `variant` stretches it.
std::pair<Surface, Labels> creature(int variant, int subdivisions = 3) {
  return test::lopsided_creature(variant, subdivisions);
}

TEST(LabelFeatures, AreScaleInvariant) {
  const Surface s = creature(1).first;
  Surface big = s;
  for (auto& p : big.vertices) p = 3.0 * p + Vec3(5, -2, 1);
  const FeatureMatrix a = face_features(s), b = face_features(big);
  ASSERT_EQ(a.rows(), s.num_faces());
  ASSERT_EQ(a.cols(), static_cast<int>(feature_names(FeatureOptions{}).size()));
  ASSERT_TRUE(a.allFinite());
  for (int j = 0; j < a.cols(); ++j) {
    const double range = std::max(1e-3f, a.col(j).maxCoeff() - a.col(j).minCoeff());
    const double diff = (a.col(j) - b.col(j)).cwiseAbs().maxCoeff();
    EXPECT_LT(diff / range, 1e-3) << feature_names(FeatureOptions{})[j];
  }
}

TEST(LabelFeatures, SeparateThinFromThick) {
  const auto [s, l] = creature(2);
  const FeatureMatrix X = face_features(s);
  const auto names = feature_names(FeatureOptions{});
  const int sdf = static_cast<int>(std::find(names.begin(), names.end(), "sdf/sqrtA") - names.begin());
  double head = 0, body = 0;
  int nh = 0, nb = 0;
  for (int f = 0; f < s.num_faces(); ++f) {
    if (l.face[f] == 2) body += X(f, sdf), ++nb;
    else head += X(f, sdf), ++nh;
  }
  EXPECT_LT(head / nh, 0.9 * body / nb);  // the head is thinner
}

TEST(LabelBoost, LearnsASeparableToyProblem) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(0, 1);
  const int n = 2000;
  FeatureMatrix X(n, 3);
  std::vector<float> y(n);
  for (int i = 0; i < n; ++i) {
    X(i, 0) = u(rng), X(i, 1) = u(rng), X(i, 2) = u(rng);
    y[i] = X(i, 0) > 0.3f && X(i, 2) < 0.7f ? 1.0f : -1.0f;
  }
  const GentleBoost c = GentleBoost::train(bin_features(X, 64), y, std::vector<double>(n, 1.0), {50, 64});
  int correct = 0;
  for (int i = 0; i < n; ++i) correct += (c.score(X, i) > 0) == (y[i] > 0);
  EXPECT_GE(correct, n * 0.98);
  // The informative features come first; the noise feature 1 only once the data are separated.
  for (int k = 0; k < 8; ++k) EXPECT_NE(c.stumps()[k].feature, 1);
}

TEST(LabelGraphCut, EnergyNeverIncreasesAndBeatsUnaryOnNoise) {
  const Surface s = test::icosphere(3);
  const FaceGraph g = face_graph(s);
  const int n = s.num_faces(), K = 3;
  std::vector<int> truth(n);
  for (int f = 0; f < n; ++f) truth[f] = g.centroid[f].z() > 0.4 ? 0 : g.centroid[f].z() > -0.4 ? 1 : 2;
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  LabelingEnergy E;
  E.unary.resize(n, K);
  for (int f = 0; f < n; ++f) {
    const int shown = u(rng) < 0.3 ? static_cast<int>(u(rng) * K) % K : truth[f];
    for (int l = 0; l < K; ++l) E.unary(f, l) = -std::log(l == shown ? 0.6 : 0.2);
  }
  E.arcs = g.arcs;
  E.weight.assign(g.arcs.size(), 0.5);
  E.compat = Eigen::MatrixXd::Ones(K, K) - Eigen::MatrixXd::Identity(K, K);
  E.compat(0, 2) = E.compat(2, 0) = 3.0;  // not a metric: swap moves are needed
  const std::vector<int> init = unary_labels(E.unary);
  const SwapResult r = alpha_beta_swap(E, init);
  ASSERT_GE(r.energies.size(), 2u);
  for (std::size_t k = 1; k < r.energies.size(); ++k) EXPECT_LE(r.energies[k], r.energies[k - 1] + 1e-12);
  EXPECT_NEAR(r.energies.back(), E.value(r.labels), 1e-9);
  const double acc_unary = labeling_accuracy(g.area, truth, init);
  const double acc_cut = labeling_accuracy(g.area, truth, r.labels);
  EXPECT_LT(acc_unary, 0.85);
  EXPECT_GT(acc_cut, 0.93);
  EXPECT_GT(acc_cut, acc_unary + 0.1);
}

TEST(LabelAccuracy, Eq5IgnoresLabelNamesAndPenalizesMerges) {
  const std::vector<double> a{1, 1, 1, 1};
  const std::vector<int> t{0, 0, 1, 1};
  EXPECT_DOUBLE_EQ(pair_accuracy(a, t, t, a, t, t), 1.0);
  // The same segmentation under swapped names is a perfect correspondence.
  EXPECT_DOUBLE_EQ(pair_accuracy(a, t, {1, 1, 0, 0}, a, t, {1, 1, 0, 0}), 1.0);
  // Everything one label: half the face pairs (those of different true labels) are wrong.
  EXPECT_DOUBLE_EQ(pair_accuracy(a, t, {0, 0, 0, 0}, a, t, {0, 0, 0, 0}), 0.5);
  EXPECT_DOUBLE_EQ(labeling_accuracy({1, 3}, {0, 1}, {0, 0}), 0.25);
}

struct Trained {
  std::vector<PreparedMesh> meshes;
  std::vector<Labels> labels;
  Model model;
};

Trained train_creatures(int count) {
  Trained t;
  t.meshes.reserve(count + 1);
  for (int i = 0; i <= count; ++i) {
    auto [s, l] = creature(10 + i);
    t.meshes.push_back(prepare(s, FeatureOptions{}));
    t.labels.push_back(l);
  }
  std::vector<Example> ex;
  for (int i = 0; i < count; ++i) ex.push_back({&t.meshes[i], t.labels[i].face, "c" + std::to_string(i)});
  TrainOptions o;
  o.boost.rounds = 60;
  t.model = train({"tip", "head", "body"}, ex, o);
  return t;
}

TEST(LabelModel, LabelsAnUnseenCreature) {
  const Trained t = train_creatures(4);
  const LabelResult r = apply(t.model, t.meshes.back());
  const double acc = labeling_accuracy(t.meshes.back().graph.area, t.labels.back().face, r.labels);
  EXPECT_GT(acc, 0.9);
  EXPECT_GE(acc + 1e-9, labeling_accuracy(t.meshes.back().graph.area, t.labels.back().face, r.unary) - 0.02);
  EXPECT_EQ(t.model.compat(0, 0), 0.0);
  EXPECT_GT(t.model.compat(0, 2), t.model.compat(0, 1));  // tip never touches body
}

TEST(LabelModel, RoundTripsAndRejectsOtherVersionsAndLabels) {
  const Trained t = train_creatures(3);
  const auto dir = test::temp_dir("label_model");
  save_model(t.model, dir / "m.json");
  const Model back = load_model(dir / "m.json");
  EXPECT_EQ(back.labels, t.model.labels);
  EXPECT_EQ(back.params.lambda, t.model.params.lambda);
  const Eigen::MatrixXd p0 = probabilities(t.model, t.meshes.back().features);
  const Eigen::MatrixXd p1 = probabilities(back, t.meshes.back().features);
  EXPECT_LT((p0 - p1).cwiseAbs().maxCoeff(), 1e-12);

  std::string text = test::read_file(dir / "m.json");
  const auto at = text.find("\"version\":1");
  ASSERT_NE(at, std::string::npos);
  test::write_file(dir / "v99.json", text.substr(0, at) + "\"version\":99" + text.substr(at + 11));
  try {
    load_model(dir / "v99.json");
    FAIL() << "version 99 accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("version 99"), std::string::npos) << e.what();
  }
  test::write_file(dir / "bad.json", text.substr(0, text.size() / 2));
  EXPECT_THROW(load_model(dir / "bad.json"), InputError);
  EXPECT_THROW(load_model(dir / "missing.json"), InputError);

  Labels other;
  other.names = {"Head", "tentacle"};
  other.face = {0, 1, 1};
  try {
    model_labels_of(back, other, "octopus.off");
    FAIL() << "unknown label accepted";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("octopus.off"), std::string::npos) << msg;
    EXPECT_NE(msg.find("tentacle"), std::string::npos) << msg;
    EXPECT_NE(msg.find("other labels"), std::string::npos) << msg;
  }
  other.face = {0, 0, 0};  // "Head" matches "head" case-insensitively; unused names are fine
  EXPECT_EQ(model_labels_of(back, other, "x"), (std::vector<int>{1, 1, 1}));
}

}  // namespace
}  // namespace graft::label
