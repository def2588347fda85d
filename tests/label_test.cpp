// core/label: features, GentleBoost, alpha-beta swap, model files, accuracy (van Kaick et al. 2011,
// "Prior Knowledge for Part Correspondence").
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <map>
#include <random>
#include <set>

#include "core/label/context.hpp"
#include "core/label/evaluate.hpp"
#include "core/label/joint.hpp"
#include "core/label/model.hpp"
#include "core/synth/creature.hpp"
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
    if (l.face[f] == 2)
      body += X(f, sdf), ++nb;
    else
      head += X(f, sdf), ++nh;
  }
  EXPECT_LT(head / nh, 0.9 * body / nb);  // the head is thinner
}

// A flat 2 x 1 rectangle in the plane z = 0, 40 x 20 squares of two triangles each.
Surface flat_sheet() {
  Surface sheet;
  const int nx = 40, ny = 20;
  for (int j = 0; j <= ny; ++j)
    for (int i = 0; i <= nx; ++i) sheet.vertices.emplace_back(2.0 * i / nx - 1.0, 1.0 * j / ny - 0.5, 0.0);
  for (int j = 0; j < ny; ++j)
    for (int i = 0; i < nx; ++i) {
      const int a = j * (nx + 1) + i, b = a + 1, c = a + nx + 1, d = c + 1;
      sheet.faces.push_back({a, b, d});
      sheet.faces.push_back({a, d, c});
    }
  return sheet;
}

// Spin image mass of face f per height bin (summed over the radial bins): 0 and 1 below the
// face's tangent plane, 2 across it, 3 and 4 above (along the normal).
std::array<double, 5> spin_heights(const FeatureMatrix& X, const std::vector<std::string>& names, int f) {
  std::array<double, 5> h{};
  for (std::size_t c = 0; c < names.size(); ++c)
    if (names[c].rfind("spin.r", 0) == 0) h.at(names[c][9] - '0') += X(f, static_cast<int>(c));  // spin.rR.hH@
  return h;
}

// A flat sheet lies in every face's tangent plane; a sphere falls away below it (behind the
// outward normal), and the same sphere turned inside out (a concave bowl, like the body around a
// part's base) rises above it.
TEST(LabelFeatures, SpinImagesSeeWhereTheSurfaceTurnsAway) {
  const FeatureOptions o;
  const auto names = feature_names(o);
  ASSERT_EQ(names.size(), 85u);
  EXPECT_EQ(names[60], "spin.r0.h0@0.2");
  EXPECT_EQ(names.back(), "spin.r4.h4@0.2");
  const Surface sheet = flat_sheet();
  const Surface ball = test::icosphere(4);
  Surface bowl = ball;
  for (auto& t : bowl.faces) std::swap(t[1], t[2]);
  const FeatureMatrix S = face_features(sheet, o), B = face_features(ball, o), W = face_features(bowl, o);
  for (int f = 0; f < sheet.num_faces(); ++f) {
    const auto h = spin_heights(S, names, f);
    ASSERT_NEAR(h[0] + h[1] + h[2] + h[3] + h[4], 1.0, 1e-5) << f;
    ASSERT_NEAR(h[2], 1.0, 1e-5) << f;
  }
  double below = 0;
  for (int f = 0; f < ball.num_faces(); ++f) {
    const auto h = spin_heights(B, names, f), w = spin_heights(W, names, f);
    ASSERT_NEAR(h[0] + h[1] + h[2] + h[3] + h[4], 1.0, 1e-5) << f;
    ASSERT_LT(h[3] + h[4], 1e-6) << f;  // nothing of a sphere lies above its tangent planes
    below += (h[0] + h[1]) / ball.num_faces();
    for (int k = 0; k < 5; ++k) ASSERT_NEAR(w[k], h[4 - k], 1e-5) << f << " bin " << k;
  }
  EXPECT_GT(below, 0.3);  // about 0.44 of each neighbourhood's area for a sphere
}

double angle_degrees(const Vec3& a, const Vec3& b) {
  return std::acos(std::min(1.0, std::abs(a.normalized().dot(b.normalized())))) * 180 / M_PI;
}

// A quadruped in its rest pose is its own mirror image in the plane x = 0 (its left is +X).
// Turned, scaled and moved, the plane found turns with it; the legs and ears stand off it, the
// tail on it.
TEST(LabelSymmetry, FindsTheMirrorPlaneOfABilateralCreatureInAnyOrientation) {
  const synth::Creature c = synth::make_creature(synth::template_params("quadruped"));
  const FaceGraph g = face_graph(c.surface);
  const SymmetryPlane p = reflective_symmetry(c.surface, g);
  EXPECT_LT(angle_degrees(p.normal, Vec3(1, 0, 0)), 2.0);
  EXPECT_LT(std::abs(p.offset), 0.01);
  EXPECT_LT(p.cost, 0.01);

  const Eigen::Matrix3d R = Eigen::AngleAxisd(0.9, Vec3(0.3, -0.8, 0.5).normalized()).toRotationMatrix();
  Surface turned = c.surface;
  for (auto& v : turned.vertices) v = 2.5 * (R * v) + Vec3(3, -1, 4);
  const SymmetryPlane q = reflective_symmetry(turned, face_graph(turned));
  EXPECT_LT(angle_degrees(q.normal, R * Vec3(1, 0, 0)), 2.0);
  EXPECT_LT(std::abs(q.normal.dot(Vec3(3, -1, 4)) - q.offset), 0.025);  // through the moved origin
  EXPECT_LT(q.cost, 0.01);

  const FeatureMatrix X = face_features(c.surface, g, FeatureOptions{});
  const auto names = feature_names(FeatureOptions{});
  const int off = static_cast<int>(std::find(names.begin(), names.end(), "sym/max") - names.begin());
  ASSERT_LT(off, X.cols());
  std::map<std::string, std::pair<double, double>> mean;  // label -> (area x offset, area)
  for (int f = 0; f < c.surface.num_faces(); ++f) {
    auto& m = mean[c.label_names[c.face_label[f]]];
    m.first += g.area[f] * X(f, off);
    m.second += g.area[f];
  }
  auto at = [&](const char* label) { return mean.at(label).first / mean.at(label).second; };
  EXPECT_GT(at("leg"), 3 * at("tail"));  // measured 0.70 vs 0.10 of the farthest face's distance
  EXPECT_GT(at("leg"), 1.3 * at("torso"));
  EXPECT_GT(at("earhorn"), 1.3 * at("head"));
}

// The same quadruped with an odd part: a ball on its left flank, big enough to turn the
// principal axes, so the plane must come from the refinement rather than from an axis. And a flat
// rectangle, whose own plane mirrors every point onto itself: the plane found must be one of its
// two true mirrors (normal in the sheet), not the sheet itself.
TEST(LabelSymmetry, AnOddPartDoesNotTurnThePlaneAndASheetIsNotItsOwnMirror) {
  Surface s = synth::make_creature(synth::template_params("quadruped")).surface;
  const int base = s.num_vertices();
  const Surface ball = test::icosphere(2, 0.1);
  for (const Vec3& v : ball.vertices) s.vertices.push_back(v + Vec3(0.55, 0.35, 0.25));
  for (const Tri& t : ball.faces) s.faces.push_back({t[0] + base, t[1] + base, t[2] + base});
  const FaceGraph g = face_graph(s);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  Vec3 centre = Vec3::Zero();
  for (int f = 0; f < s.num_faces(); ++f) centre += g.area[f] * g.centroid[f] / g.total_area;
  for (int f = 0; f < s.num_faces(); ++f)
    cov += g.area[f] * (g.centroid[f] - centre) * (g.centroid[f] - centre).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  double nearest_axis = 90;
  for (int k = 0; k < 3; ++k)
    nearest_axis = std::min(nearest_axis, angle_degrees(es.eigenvectors().col(k), Vec3(1, 0, 0)));
  EXPECT_GT(nearest_axis, 4.0);  // the ball turns the axes off the mirror's normal
  const SymmetryPlane p = reflective_symmetry(s, g);
  EXPECT_LT(angle_degrees(p.normal, Vec3(1, 0, 0)), 2.0) << "axes off by " << nearest_axis << " degrees";
  EXPECT_LT(std::abs(p.offset), 0.02);

  const Surface sheet = flat_sheet();
  const SymmetryPlane q = reflective_symmetry(sheet, face_graph(sheet));
  EXPECT_LT(std::abs(q.normal.z()), 0.02) << q.normal.transpose();
  EXPECT_LT(std::min(angle_degrees(q.normal, Vec3(1, 0, 0)), angle_degrees(q.normal, Vec3(0, 1, 0))), 2.0);
  EXPECT_LT(q.cost, 0.01);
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

// Splits without features: only paths and creatures matter to them.
std::vector<LabeledMesh> split_fixture(int creatures, int per_creature) {
  std::vector<LabeledMesh> out;
  for (int c = 0; c < creatures; ++c)
    for (int r = 0; r < per_creature; ++r) {
      LabeledMesh m;
      m.path = "db/c" + std::to_string(c) + "_" + std::to_string(r) + ".off";
      if (per_creature > 1) m.creature = "c" + std::to_string(c);
      out.push_back(std::move(m));
    }
  return out;
}

std::vector<const LabeledMesh*> pointers(const std::vector<LabeledMesh>& ms) {
  std::vector<const LabeledMesh*> out;
  for (const auto& m : ms) out.push_back(&m);
  return out;
}

std::set<std::string> paths(const std::vector<const LabeledMesh*>& ms) {
  std::set<std::string> out;
  for (const auto* m : ms) out.insert(m->path.string());
  return out;
}

// PSB-sized categories: 6 of 10 meshes to train, 4 to test, disjoint, and another --seed gives
// other partitions (a fixed seed the same ones: the development splits stay reproducible).
TEST(LabelSplit, SeedsGiveDisjointReproducibleAndDifferentPartitions) {
  const auto meshes = split_fixture(10, 1);
  const auto all = pointers(meshes);
  SplitOptions dev, fresh;
  fresh.seed = 1001;
  int differ = 0;
  for (int k = 0; k < 5; ++k) {
    const Split a = split_category(all, dev, k), b = split_category(all, fresh, k);
    for (const Split* s : {&a, &b}) {
      ASSERT_EQ(s->train.size(), 6u);
      ASSERT_EQ(s->test.size(), 4u);
      std::set<std::string> both = paths(s->train);
      for (const auto& p : paths(s->test)) EXPECT_TRUE(both.insert(p).second) << p << " is in both sets";
      EXPECT_EQ(both.size(), 10u);
    }
    EXPECT_EQ(paths(split_category(all, dev, k).test), paths(a.test));
    differ += paths(a.test) != paths(b.test);
  }
  EXPECT_GE(differ, 4) << "seed 1001 repeats the development partitions";
}

// A generated database's `_lo` and `_hi` twins are one creature: both train or both test, or
// the test score would partly be a look-up of the twin's labels.
TEST(LabelSplit, TwinsOfACreatureStayOnOneSide) {
  const auto meshes = split_fixture(6, 2);
  const auto all = pointers(meshes);
  for (unsigned seed : {1u, 2u, 3u, 1001u}) {
    SplitOptions o;
    o.seed = seed;
    for (int k = 0; k < 5; ++k) {
      const Split s = split_category(all, o, k);
      ASSERT_FALSE(s.train.empty());
      ASSERT_GE(s.test.size(), 2u);
      EXPECT_EQ(s.train.size() + s.test.size(), 12u);
      std::set<std::string> train_creatures;
      for (const auto* m : s.train) train_creatures.insert(m->creature);
      for (const auto* m : s.test) EXPECT_FALSE(train_creatures.count(m->creature)) << m->path << " seed " << seed;
    }
  }
  // One creature alone cannot be split into training and test meshes.
  EXPECT_TRUE(split_category(pointers(split_fixture(1, 3)), SplitOptions{}, 0).train.empty());
}

// Twins are known from the generator's manifest, also when the folder evaluated is one family
// below it; a manifest that cannot be read is a warning, not an error.
TEST(LabelSplit, CreatureKeysComeFromTheManifest) {
  const auto dir = test::temp_dir("label_creature_keys");
  test::write_file(dir / "manifest.json", R"({"generator": "graft generate", "meshes": [
    {"files": {"mesh": "biped/biped_000_lo.off"}, "same_creature_as": ["biped/biped_000_hi.off"]},
    {"files": {"mesh": "biped/biped_000_hi.off"}, "same_creature_as": ["biped/biped_000_lo.off"]},
    {"files": {"mesh": "biped/biped_001.off"}, "same_creature_as": []}]})");
  fs::create_directories(dir / "biped");
  for (const fs::path& from : {dir, dir / "biped"}) {
    std::vector<std::string> warnings;
    const auto keys = creature_keys(from, warnings);
    EXPECT_TRUE(warnings.empty());
    ASSERT_EQ(keys.size(), 3u);
    const auto lo = keys.find(fs::absolute(dir / "biped" / "biped_000_lo.off").lexically_normal());
    const auto hi = keys.find(fs::absolute(dir / "biped" / "biped_000_hi.off").lexically_normal());
    const auto one = keys.find(fs::absolute(dir / "biped" / "biped_001.off").lexically_normal());
    ASSERT_TRUE(lo != keys.end() && hi != keys.end() && one != keys.end());
    EXPECT_EQ(lo->second, hi->second);
    EXPECT_NE(lo->second, one->second);
  }
  test::write_file(dir / "manifest.json", R"({"generator": "graft generate", "meshes": [{"files": 3}]})");
  std::vector<std::string> warnings;
  EXPECT_TRUE(creature_keys(dir, warnings).empty());
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("manifest.json"), std::string::npos) << warnings[0];
}

// The label space of a split is its training meshes' own, not the whole category's: a label only
// a test mesh has is not in the model, and its faces count as wrong.
TEST(LabelSplit, EachSplitsModelKnowsOnlyItsTrainingMeshesLabels) {
  SplitOptions o;
  o.splits = 1;
  o.train.boost.rounds = 10;
  o.train.context = TrainOptions::Context::off;
  Dataset data;
  for (int i = 0; i < 3; ++i) {
    auto [s, l] = creature(20 + i);
    LabeledMesh m;
    m.path = "c" + std::to_string(i) + ".off";
    m.category = "Creature";
    m.labels = l;
    m.prepared = prepare(s, o.train.features);
    data.meshes.push_back(std::move(m));
  }
  std::vector<const LabeledMesh*> all;
  for (const auto& m : data.meshes) all.push_back(&m);
  const Split split = split_category(all, o, 0);
  ASSERT_EQ(split.train.size(), 1u);
  ASSERT_EQ(split.test.size(), 2u);
  // The first test mesh calls its tip "fin".
  LabeledMesh& odd = data.meshes[split.test[0] - data.meshes.data()];
  const int tip = odd.labels.find("tip");
  ASSERT_GE(tip, 0);
  odd.labels.names[tip] = "fin";
  double fin_area = 0, area = 0;
  for (std::size_t f = 0; f < odd.labels.face.size(); ++f) {
    area += odd.prepared.graph.area[f];
    if (odd.labels.face[f] == tip) fin_area += odd.prepared.graph.area[f];
  }
  ASSERT_GT(fin_area, 0.0);

  const Evaluation ev = cross_validate(data, o);
  ASSERT_EQ(ev.categories.size(), 1u);
  const CategoryScore& c = ev.categories[0];
  ASSERT_EQ(c.split_labels.size(), 1u);
  EXPECT_EQ(c.split_labels[0], (std::vector<std::string>{"body", "head", "tip"}));
  // The category's confusion still has a row for fin: all of it labeled something else.
  const auto fin = std::find(c.labels.begin(), c.labels.end(), "fin") - c.labels.begin();
  ASSERT_LT(fin, static_cast<long>(c.labels.size()));
  double row = 0;
  for (double x : c.confusion[fin]) row += x;
  EXPECT_GT(row, 0.0);
  EXPECT_EQ(c.confusion[fin][fin], 0.0);
  for (const auto& m : ev.meshes) {
    if (m.path == odd.path.string()) {
      EXPECT_LE(m.accuracy, 1.0 - fin_area / area + 1e-9);
    }
  }
}

struct Trained {
  std::vector<PreparedMesh> meshes;
  std::vector<Labels> labels;
  Model model;
};

Trained train_creatures(int count, bool joint = true, const FeatureOptions& features = {},
                        TrainOptions::Context context = TrainOptions::Context::choose) {
  Trained t;
  t.meshes.reserve(count + 1);
  for (int i = 0; i <= count; ++i) {
    auto [s, l] = creature(10 + i);
    t.meshes.push_back(prepare(s, features));
    t.labels.push_back(l);
  }
  std::vector<Example> ex;
  for (int i = 0; i < count; ++i) ex.push_back({&t.meshes[i], t.labels[i].face, "c" + std::to_string(i)});
  TrainOptions o;
  o.features = features;
  o.boost.rounds = 60;
  o.joint = joint;
  o.context = context;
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

// The application's models label single meshes only: no pair classifier and no nu, the same
// labels as a full model (the per-label classifiers and lambda, mu are chosen alike), and the
// inter-mesh arcs refuse it.
TEST(LabelModel, SingleMeshModelLabelsAlikeWithoutThePairClassifier) {
  const Trained full = train_creatures(4);
  const Trained single = train_creatures(4, false);
  EXPECT_TRUE(full.model.assignment.trained);
  EXPECT_FALSE(single.model.assignment.trained);
  EXPECT_EQ(single.model.params.nu, 0.0);
  EXPECT_EQ(single.model.params.lambda, full.model.params.lambda);
  EXPECT_EQ(single.model.params.mu, full.model.params.mu);
  const LabelResult a = apply(full.model, full.meshes.back()), b = apply(single.model, single.meshes.back());
  EXPECT_EQ(a.labels, b.labels);
  EXPECT_GT(labeling_accuracy(single.meshes.back().graph.area, single.labels.back().face, b.labels), 0.9);
  EXPECT_THROW(inter_mesh_arcs(single.model.assignment, single.meshes[0].features, single.meshes[1].features),
               InputError);
  const auto dir = test::temp_dir("label_model_single");
  save_model(single.model, dir / "m.json");
  EXPECT_FALSE(load_model(dir / "m.json").assignment.trained);
}

// `old`, read from an older file, computes the first `columns` of today's 85 feature columns and
// labels the last creature as the model it was saved from did.
void expect_keeps_columns(const Trained& t, const Model& old, int columns) {
  const Surface& mesh = t.meshes.back().surface;
  const PreparedMesh again = prepare(mesh, old.features);
  ASSERT_EQ(again.features.cols(), columns);
  const FeatureMatrix now = face_features(mesh, FeatureOptions{});
  ASSERT_EQ(now.cols(), 85);
  EXPECT_EQ(again.features, now.leftCols(columns));
  EXPECT_EQ(apply(old, again).labels, apply(t.model, t.meshes.back()).labels);
}

// The model file `j`, claiming `version`, is refused as corrupt.
void expect_corrupt_as(nlohmann::json j, int version, const fs::path& path) {
  j["version"] = version;
  test::write_file(path, j.dump());
  try {
    load_model(path);
    ADD_FAILURE() << "accepted as version " << version << ": " << path;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("corrupt"), std::string::npos) << e.what();
  }
}

// A version 2 model was saved before the symmetry columns existed: no "symmetry" among its
// feature options. It keeps computing the 57 columns its classifiers were trained on, the same
// values as the first 57 of today's columns. A version 3 file must say.
TEST(LabelModel, Version2ModelsKeepTheirColumns) {
  FeatureOptions plain;
  plain.symmetry = false;
  plain.spin = false;                                                             // nor the spin images (version 5)
  const Trained t = train_creatures(3, true, plain, TrainOptions::Context::off);  // nor the context (version 4)
  ASSERT_EQ(feature_names(plain).size(), 57u);
  ASSERT_EQ(t.meshes[0].features.cols(), 57);
  const auto dir = test::temp_dir("label_model_presym");
  save_model(t.model, dir / "m.json");
  nlohmann::json j = nlohmann::json::parse(test::read_file(dir / "m.json"));
  EXPECT_EQ(j["version"], kModelVersion);
  EXPECT_EQ(j["features"]["symmetry"], false);
  EXPECT_TRUE(j["context"].is_null());
  j.erase("context");
  j["version"] = 2;
  j["features"].erase("symmetry");
  j["features"].erase("spin");
  test::write_file(dir / "v2.json", j.dump());
  const Model old = load_model(dir / "v2.json");
  EXPECT_FALSE(old.features.symmetry);
  expect_keeps_columns(t, old, 57);
  expect_corrupt_as(j, 3, dir / "v3_cut.json");  // version 3 without features.symmetry
}

// A version 4 model was saved before the spin image columns: no "spin" among its feature
// options. It computes the 60 columns it was trained on, the first 60 of today's 85, and labels
// as it did; a version 5 file must say.
TEST(LabelModel, Version4ModelsKeepTheirColumns) {
  FeatureOptions plain;
  plain.spin = false;
  const Trained t = train_creatures(3, true, plain, TrainOptions::Context::on);
  ASSERT_EQ(feature_names(plain).size(), 60u);
  ASSERT_EQ(t.meshes[0].features.cols(), 60);
  ASSERT_FALSE(t.model.stage1.empty());
  const auto dir = test::temp_dir("label_model_prespin");
  save_model(t.model, dir / "m.json");
  nlohmann::json j = nlohmann::json::parse(test::read_file(dir / "m.json"));
  EXPECT_EQ(j["features"]["spin"], false);
  j["version"] = 4;
  j["features"].erase("spin");
  test::write_file(dir / "v4.json", j.dump());
  const Model old = load_model(dir / "v4.json");
  EXPECT_FALSE(old.features.spin);
  EXPECT_TRUE(old.features.symmetry);
  expect_keeps_columns(t, old, 60);
  expect_corrupt_as(j, 5, dir / "v5_cut.json");  // version 5 without features.spin
}

TEST(LabelModel, RoundTripsAndRejectsOtherVersionsAndLabels) {
  const Trained t = train_creatures(3);
  const auto dir = test::temp_dir("label_model");
  save_model(t.model, dir / "m.json");
  const Model back = load_model(dir / "m.json");
  EXPECT_EQ(back.labels, t.model.labels);
  EXPECT_EQ(back.params.lambda, t.model.params.lambda);
  const Eigen::MatrixXd p0 = probabilities(t.model, t.meshes.back());
  const Eigen::MatrixXd p1 = probabilities(back, t.meshes.back());
  EXPECT_LT((p0 - p1).cwiseAbs().maxCoeff(), 1e-12);

  std::string text = test::read_file(dir / "m.json");
  const std::string current = "\"version\":" + std::to_string(kModelVersion);
  const auto at = text.find(current);
  ASSERT_NE(at, std::string::npos);
  test::write_file(dir / "v99.json", text.substr(0, at) + "\"version\":99" + text.substr(at + current.size()));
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

TEST(LabelAssignment, DescriptorsPartitionTheFeatures) {
  const FeatureOptions f;
  const auto d = descriptors(f);
  const auto names = feature_names(f);
  // PCA, curvature and normal spread at each of the 4 scales, then SDF, AGD, shape context, the
  // mirror plane and the spin image.
  ASSERT_EQ(d.size(), 3 * f.scales.size() + 5);
  EXPECT_EQ(d.front().name, "pca@0.025");
  EXPECT_EQ(d.front().end - d.front().begin, 3);
  EXPECT_EQ(d[1].name, "curv@0.025");
  EXPECT_EQ(d[1].end - d[1].begin, 5);
  EXPECT_EQ(d[2].name, "normal@0.025");
  EXPECT_EQ(d[d.size() - 5].name, "sdf");
  EXPECT_EQ(d[d.size() - 4].name, "agd");
  EXPECT_EQ(d[d.size() - 3].name, "gsc");
  EXPECT_EQ(d[d.size() - 3].end - d[d.size() - 3].begin, 15);
  EXPECT_EQ(d[d.size() - 2].name, "sym");
  EXPECT_EQ(d[d.size() - 2].end - d[d.size() - 2].begin, 3);
  EXPECT_EQ(d.back().name, "spin@0.2");
  EXPECT_EQ(d.back().end - d.back().begin, 25);
  FeatureOptions plain;
  plain.spin = false;
  EXPECT_EQ(descriptors(plain).back().name, "sym");
  plain.symmetry = false;
  EXPECT_EQ(descriptors(plain).back().name, "gsc");
  int next = 0;
  for (const auto& x : d) {
    EXPECT_EQ(x.begin, next) << x.name;
    EXPECT_GT(x.end, x.begin) << x.name;
    next = x.end;
  }
  EXPECT_EQ(next, static_cast<int>(names.size()));
}

// Fraction of the assignments whose faces share their true label.
double precision(const std::vector<std::array<int, 2>>& pairs, const std::vector<int>& ls, const std::vector<int>& lt) {
  if (pairs.empty()) return 0;
  int good = 0;
  for (const auto& p : pairs) good += ls[p[0]] == lt[p[1]];
  return static_cast<double>(good) / pairs.size();
}

TEST(LabelAssignment, KeepsTheCandidatesThatMatchParts) {
  std::vector<PreparedMesh> meshes;
  std::vector<Labels> labels;
  for (int i = 0; i < 5; ++i) {
    auto [s, l] = creature(70 + i);
    meshes.push_back(prepare(s, FeatureOptions{}));
    labels.push_back(l);
  }
  std::vector<AssignmentExample> ex;
  for (int i = 0; i < 3; ++i) ex.push_back({&meshes[i].features, &labels[i].face});
  BoostOptions boost;
  boost.rounds = 60;
  const AssignmentModel m = train_assignments(FeatureOptions{}, ex, boost, AssignmentOptions{}, 1);
  ASSERT_TRUE(m.trained);
  EXPECT_FALSE(m.classifier.stumps().empty());
  // An unseen pair: k = 10 nearest faces per descriptor, the union per face.
  const FeatureMatrix &S = meshes[3].features, &T = meshes[4].features;
  const auto& ls = labels[3].face;
  const auto& lt = labels[4].face;
  const std::vector<int> fs = evenly_spaced(static_cast<int>(S.rows()), 3000);
  const std::vector<int> ft = evenly_spaced(static_cast<int>(T.rows()), 3000);
  const Candidates c = candidate_assignments(m, S, fs, T, ft);
  ASSERT_EQ(c.distance.rows(), static_cast<Eigen::Index>(c.pairs.size()));
  ASSERT_EQ(c.distance.cols(), static_cast<Eigen::Index>(m.descriptors.size()));
  EXPECT_GE(c.pairs.size(), fs.size() * 10);                         // at least k per face
  EXPECT_LE(c.pairs.size(), fs.size() * 10 * m.descriptors.size());  // at most k per descriptor
  const std::vector<InterArc> arcs = inter_mesh_arcs(m, S, T);
  EXPECT_EQ(arcs.size(), static_cast<std::size_t>(0.2 * c.pairs.size()));
  std::vector<std::array<int, 2>> kept;
  for (const auto& a : arcs) {
    EXPECT_GT(a.sigma, 0.0);
    EXPECT_LT(a.sigma, 1.0);
    kept.push_back({a.s, a.t});
  }
  // The confidence ranks: the kept 20 % are more often right than the candidates they come from.
  const double all = precision(c.pairs, ls, lt), top = precision(kept, ls, lt);
  std::printf("candidates %zu, precision %.3f; kept %zu, precision %.3f\n", c.pairs.size(), all, kept.size(), top);
  EXPECT_GT(top, all + 0.03);
  EXPECT_GT(top, 0.9);
  for (std::size_t k = 1; k < arcs.size(); ++k) EXPECT_LE(arcs[k].sigma, arcs[k - 1].sigma + 1e-12);
  // A single training mesh gives no pairs: untrained, and asking for arcs is a clear error.
  const AssignmentModel none = train_assignments(FeatureOptions{}, {ex[0]}, boost, AssignmentOptions{}, 1);
  EXPECT_FALSE(none.trained);
  EXPECT_THROW(inter_mesh_arcs(none, S, T), InputError);
}

TEST(LabelJoint, LabelsAPairWithMatchingParts) {
  Trained t = train_creatures(4);
  ASSERT_TRUE(t.model.assignment.trained);
  ASSERT_TRUE(t.model.info.contains("nu_grid"));
  EXPECT_EQ(t.model.info["nu_grid"].size(), TrainOptions{}.nus.size());
  const auto& nus = TrainOptions{}.nus;
  EXPECT_NE(std::find(nus.begin(), nus.end(), t.model.params.nu), nus.end());
  auto [s, l] = creature(90);
  const PreparedMesh other = prepare(s, FeatureOptions{});
  const PreparedMesh& a = t.meshes.back();
  const auto& ta = t.labels.back().face;
  for (const double nu : {0.0, 1.0, 4.0}) {
    JointOptions o;
    o.nu = nu;
    const JointResult j = label_pair(t.model, a, other, o);
    EXPECT_EQ(j.nu, nu);
    EXPECT_GT(j.inter_arcs, 0);
    ASSERT_EQ(j.a.labels.size(), a.graph.area.size());
    ASSERT_EQ(j.b.labels.size(), other.graph.area.size());
    const double eq5 = pair_accuracy(a.graph.area, ta, j.a.labels, other.graph.area, l.face, j.b.labels);
    EXPECT_GT(eq5, 0.9) << "nu " << nu;
    // The part correspondence: every label is a part on both meshes, of about its true area.
    for (int label = 0; label < 3; ++label) {
      double got_a = 0, want_a = 0, got_b = 0, want_b = 0;
      for (std::size_t f = 0; f < ta.size(); ++f) {
        got_a += (j.a.labels[f] == label) * a.graph.area[f];
        want_a += (ta[f] == label) * a.graph.area[f];
      }
      for (std::size_t f = 0; f < l.face.size(); ++f) {
        got_b += (j.b.labels[f] == label) * other.graph.area[f];
        want_b += (l.face[f] == label) * other.graph.area[f];
      }
      EXPECT_NEAR(got_a / a.graph.total_area, want_a / a.graph.total_area, 0.05) << "label " << label << " nu " << nu;
      EXPECT_NEAR(got_b / other.graph.total_area, want_b / other.graph.total_area, 0.05)
          << "label " << label << " nu " << nu;
    }
    if (nu == 0.0) {
      // Without the inter-mesh term the joint labeling is each mesh's own graph cut.
      EXPECT_EQ(j.a.labels, apply(t.model, a).labels);
      EXPECT_EQ(j.b.labels, apply(t.model, other).labels);
    }
  }
}

TEST(LabelJoint, InterMeshArcsPullAnUncertainMeshTowardsItsPartner) {
  // The unary term of mesh B is made uninformative (uniform probabilities): alone, its labeling
  // is arbitrary; jointly with A, the inter-mesh arcs carry A's parts over to B.
  Trained t = train_creatures(4);
  auto [s, l] = creature(91);
  const PreparedMesh b = prepare(s, FeatureOptions{});
  const PreparedMesh& a = t.meshes.back();
  const LabelResult ra = apply(t.model, a);
  LabelResult rb;
  rb.prob = Eigen::MatrixXd::Constant(b.surface.num_faces(), 3, 1.0 / 3);
  rb.unary.assign(b.surface.num_faces(), 0);
  rb.labels = rb.unary;
  const std::vector<InterArc> arcs = inter_mesh_arcs(t.model.assignment, a.features, b.features);
  EnergyParams p = t.model.params;
  p.nu = 4.0;
  const JointResult j = joint_labeling(t.model, a, ra, b, rb, arcs, p);
  const double alone = labeling_accuracy(b.graph.area, l.face, rb.labels);
  const double joint = labeling_accuracy(b.graph.area, l.face, j.b.labels);
  std::printf("uninformed mesh: %.3f alone, %.3f jointly (%zu arcs)\n", alone, joint, arcs.size());
  EXPECT_GT(joint, 0.8);
  EXPECT_GT(joint, alone + 0.2);
}

TEST(LabelModel, ReadsVersion1ForSingleMeshesAndRefusesItsJointLabeling) {
  const Trained t = train_creatures(3, true, {}, TrainOptions::Context::off);  // version 1 had no context either
  const auto dir = test::temp_dir("label_model_v1");
  save_model(t.model, dir / "m.json");
  nlohmann::json j = nlohmann::json::parse(test::read_file(dir / "m.json"));
  EXPECT_EQ(j["version"], kModelVersion);
  ASSERT_TRUE(j["assignment"].is_object());
  EXPECT_EQ(j["energy"]["nu"].get<double>(), t.model.params.nu);
  const Model back = load_model(dir / "m.json");
  EXPECT_TRUE(back.assignment.trained);
  EXPECT_EQ(back.assignment.scale, t.model.assignment.scale);
  EXPECT_EQ(back.assignment.classifier.stumps().size(), t.model.assignment.classifier.stumps().size());
  const std::vector<InterArc> arcs0 = inter_mesh_arcs(t.model.assignment, t.meshes[0].features, t.meshes[1].features);
  const std::vector<InterArc> arcs1 = inter_mesh_arcs(back.assignment, t.meshes[0].features, t.meshes[1].features);
  ASSERT_EQ(arcs0.size(), arcs1.size());
  for (std::size_t k = 0; k < arcs0.size(); ++k) {
    EXPECT_EQ(arcs0[k].s, arcs1[k].s);
    EXPECT_EQ(arcs0[k].t, arcs1[k].t);
    EXPECT_NEAR(arcs0[k].sigma, arcs1[k].sigma, 1e-6);
  }
  // What a version 1 file holds: no assignment classifier, no nu, no context.
  j["version"] = 1;
  j.erase("context");
  j.erase("assignment");
  j["energy"].erase("nu");
  test::write_file(dir / "v1.json", j.dump());
  const Model old = load_model(dir / "v1.json");
  EXPECT_FALSE(old.assignment.trained);
  EXPECT_EQ(old.params.nu, 0.0);
  EXPECT_EQ(apply(old, t.meshes.back()).labels, apply(t.model, t.meshes.back()).labels);
  try {
    label_pair(old, t.meshes[0], t.meshes.back());
    FAIL() << "joint labeling with a version 1 model accepted";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("assignment classifier"), std::string::npos) << msg;
    EXPECT_NE(msg.find("version 1"), std::string::npos) << msg;
    EXPECT_NE(msg.find("train it again"), std::string::npos) << msg;
  }
  // A version 2 (or later) file without its assignment section is corrupt, not silently version 1.
  j["version"] = kModelVersion;
  j["energy"]["nu"] = 0.5;
  j["context"] = nullptr;
  test::write_file(dir / "v2_cut.json", j.dump());
  try {
    load_model(dir / "v2_cut.json");
    FAIL() << "version " << kModelVersion << " without \"assignment\" accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("assignment"), std::string::npos) << e.what();
  }
}

// The true labeling of the creature as a "first stage": the self columns are it, each ring holds
// a distribution over the labels, the ring around a tip face is mostly tip and the body lies
// farther off; scaling the mesh changes nothing.
TEST(LabelContext, PoolsAFirstLabelingOverGeodesicRings) {
  const auto [s, l] = creature(1);
  Surface big = s;
  for (auto& p : big.vertices) p = 3.0 * p + Vec3(1, 2, 3);
  const PreparedMesh a = prepare(s, FeatureOptions{}), b = prepare(big, FeatureOptions{});
  const int K = 3, nf = s.num_faces();
  Eigen::MatrixXd P = Eigen::MatrixXd::Zero(nf, K);
  for (int f = 0; f < nf; ++f) P(f, l.face[f]) = 1.0;
  const FeatureMatrix C = context_features(a.sources, a.graph.area, P);
  ASSERT_EQ(C.cols(), context_columns(K));
  ASSERT_EQ(context_names({"tip", "head", "body"}).size(), static_cast<std::size_t>(C.cols()));
  const int rings = SourceGeometry::kRings;
  double near_tip = 0, far_body = 0, tip_faces = 0;
  for (int f = 0; f < nf; ++f) {
    for (int k = 0; k < K; ++k) ASSERT_EQ(C(f, k), static_cast<float>(P(f, k)));
    for (int r = 0; r < rings; ++r) {
      const double sum = C.row(f).segment(static_cast<Eigen::Index>(K) * (1 + r), K).sum();
      ASSERT_TRUE(std::abs(sum - 1) < 1e-4 || sum == 0) << "face " << f << " ring " << r << ": " << sum;
    }
    if (l.face[f] != 0) continue;  // tip faces
    ++tip_faces;
    const double r0 = C.row(f).segment(K, K).sum(), r0_tip = C(f, K);
    near_tip += r0 > 0 ? r0_tip : 0.0;
    far_body += C(f, K * rings + 2);  // the outermost ring's body share
  }
  ASSERT_GT(tip_faces, 0);
  EXPECT_GT(near_tip / tip_faces, 0.5);
  EXPECT_GT(far_body / tip_faces, 0.5);
  // (creature(1) has no ties among the farthest-point sources: scaled, the same sources are
  // chosen, perhaps in another order.)
  const FeatureMatrix Cb = context_features(b.sources, b.graph.area, P);
  EXPECT_LT((C - Cb).cwiseAbs().maxCoeff(), 1e-3);
}

// With `choose` the grid search scores one stage and two on the held-out meshes, at every lambda
// and mu, and keeps two only if they do strictly better.
TEST(LabelModel, TheGridSearchCanChooseWhetherToUseContext) {
  const Trained t = train_creatures(4, true, {}, TrainOptions::Context::choose);
  const auto& grid = t.model.info.at("grid");
  double best[2] = {-1, -1};
  int entries[2] = {0, 0};
  for (const auto& g : grid) {
    const int c = g.at("context").get<bool>() ? 1 : 0;
    ++entries[c];
    best[c] = std::max(best[c], g.at("accuracy").get<double>());
  }
  EXPECT_GT(entries[0], 0);
  EXPECT_EQ(entries[0], entries[1]);
  std::printf("held-out accuracy: one stage %.4f, two %.4f\n", best[0], best[1]);
  EXPECT_EQ(!t.model.stage1.empty(), best[1] > best[0] + 1e-9);
  EXPECT_EQ(t.model.info.at("context").get<bool>(), !t.model.stage1.empty());
  EXPECT_DOUBLE_EQ(t.model.info.at("holdout_accuracy").get<double>(), std::max(best[0], best[1]));
}

// A model trained with context has a first stage per label and a second that reads the context
// columns; both survive the file, and a model trained without context says so (null).
TEST(LabelModel, ContextModelsUseTheContextColumnsAndRoundTrip) {
  const Trained t = train_creatures(4, true, {}, TrainOptions::Context::on);
  ASSERT_EQ(t.model.stage1.size(), t.model.labels.size());
  const int d = static_cast<int>(feature_names(t.model.features).size());
  int context_stumps = 0;
  for (const GentleBoost& c : t.model.classifiers)
    for (const Stump& st : c.stumps()) context_stumps += st.feature >= d;
  EXPECT_GT(context_stumps, 0);
  const auto dir = test::temp_dir("label_model_context");
  save_model(t.model, dir / "m.json");
  const Model back = load_model(dir / "m.json");
  EXPECT_EQ(back.stage1.size(), t.model.stage1.size());
  EXPECT_EQ(apply(back, t.meshes.back()).labels, apply(t.model, t.meshes.back()).labels);
  EXPECT_GT(labeling_accuracy(t.meshes.back().graph.area, t.labels.back().face, apply(back, t.meshes.back()).labels),
            0.9);
  // The context section cut off: the second stage's stumps now read columns the model lacks.
  nlohmann::json j = nlohmann::json::parse(test::read_file(dir / "m.json"));
  j["context"] = nullptr;
  test::write_file(dir / "cut.json", j.dump());
  EXPECT_THROW(load_model(dir / "cut.json"), InputError);
  const Trained plain = train_creatures(3, true, {}, TrainOptions::Context::off);
  EXPECT_TRUE(plain.model.stage1.empty());
  save_model(plain.model, dir / "plain.json");
  EXPECT_TRUE(nlohmann::json::parse(test::read_file(dir / "plain.json"))["context"].is_null());
  EXPECT_TRUE(load_model(dir / "plain.json").stage1.empty());
}

}  // namespace
}  // namespace graft::label
