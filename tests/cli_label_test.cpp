// `graft label train|apply|eval` through the real executable.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cmath>
#include <random>
#include <set>

#include "core/label/model.hpp"
#include "core/mesh/io.hpp"
#include "tests/support/test_support.hpp"

namespace graft {
namespace {

using test::run_graft;

using test::q;

// Lopsided creatures (a thin head with a tip on a fat body), written as OFF + PSB labels.
Mesh labeled_creature(int variant) {
  auto [s, l] = test::lopsided_creature(variant);
  Mesh m = Mesh::from_surface(s, "creature");
  m.set_labels(l);
  return m;
}

void write_labeled(const Mesh& m, const fs::path& p) {
  fs::create_directories(p.parent_path());
  save_mesh(m, p);
  save_psb_labels(m.labels(), psb_labels_path(p));
}

double accuracy(const Mesh& truth, const fs::path& labels_file) {
  const Labels got = read_psb_labels(labels_file, truth.num_faces());
  const Labels want = truth.labels();
  const Surface s = truth.to_surface();
  double good = 0, total = 0;
  for (int f = 0; f < truth.num_faces(); ++f) {
    const Tri& t = s.faces[f];
    const double a = 0.5 * (s.vertices[t[1]] - s.vertices[t[0]]).cross(s.vertices[t[2]] - s.vertices[t[0]]).norm();
    total += a;
    if (label_key(got.names[got.face[f]]) == label_key(want.names[want.face[f]])) good += a;
  }
  return good / total;
}

TEST(CliLabel, TrainApplyEval) {
  const auto dir = test::temp_dir("cli_label");
  for (int i = 0; i < 3; ++i)
    write_labeled(labeled_creature(20 + i), dir / "train" / "Creature" / ("c" + std::to_string(i) + ".off"));
  for (int i = 0; i < 2; ++i)
    write_labeled(labeled_creature(30 + i), dir / "test" / "Creature" / ("t" + std::to_string(i) + ".off"));
  save_mesh(labeled_creature(40), dir / "train" / "Creature" / "unlabeled.off");

  auto r = run_graft("label train --db " + q(dir / "train") + " --out " + q(dir / "model.json") + " --rounds 60");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("unlabeled.off: no labels"), std::string::npos) << r.err;
  const auto model = nlohmann::json::parse(test::read_file(dir / "model.json"));
  EXPECT_EQ(model["format"], "graft-label-model");
  EXPECT_EQ(model["version"], label::kModelVersion);
  EXPECT_TRUE(model["assignment"].is_object());
  EXPECT_EQ(model["labels"], (std::vector<std::string>{"body", "head", "tip"}));

  // An unlabeled mesh gets labels.
  const Mesh plain = labeled_creature(41);
  save_mesh(plain, dir / "plain.off");
  r = run_graft("label apply --model " + q(dir / "model.json") + " " + q(dir / "plain.off") + " --out " +
                q(dir / "plain_labels.txt"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("labeled " + std::to_string(plain.num_faces()) + " faces"), std::string::npos) << r.out;
  EXPECT_GT(accuracy(plain, dir / "plain_labels.txt"), 0.85);
  // The written labels make the mesh a labeled one.
  EXPECT_TRUE(load_mesh(dir / "plain.off").has_labels());

  r = run_graft("label eval --model " + q(dir / "model.json") + " --db " + q(dir / "test") + " --json " +
                q(dir / "eval.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("Creature"), std::string::npos) << r.out;
  const auto ev = nlohmann::json::parse(test::read_file(dir / "eval.json"));
  EXPECT_EQ(ev["categories"]["Creature"]["pairs"], 1);
  EXPECT_GT(ev["categories"]["Creature"]["eq5"].get<double>(), 0.8);
  EXPECT_EQ(ev["meshes"].size(), 2u);
  // Each test pair on its own: here the category's one pair, so its scores are the means.
  ASSERT_EQ(ev["pairs"].size(), 1u);
  const auto& pair = ev["pairs"][0];
  EXPECT_EQ(pair["category"], "Creature");
  EXPECT_EQ(
      std::set<std::string>({pair["a"].get<std::string>(), pair["b"].get<std::string>()}),
      std::set<std::string>({ev["meshes"][0]["path"].get<std::string>(), ev["meshes"][1]["path"].get<std::string>()}));
  EXPECT_NE(pair["a"], pair["b"]);
  EXPECT_DOUBLE_EQ(pair["eq5"].get<double>(), ev["categories"]["Creature"]["eq5"].get<double>());
  EXPECT_DOUBLE_EQ(pair["eq5_joint"].get<double>(), ev["categories"]["Creature"]["eq5_joint"].get<double>());
  EXPECT_GT(pair["inter_arcs"].get<int>(), 0);

  // Joint labeling of a pair: both label files and the part correspondence.
  r = run_graft("label pair --model " + q(dir / "model.json") + " " + q(dir / "test" / "Creature" / "t0.off") + " " +
                q(dir / "plain.off") + " --out-dir " + q(dir / "pair"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_GT(accuracy(load_mesh(dir / "test" / "Creature" / "t0.off"), dir / "pair" / "t0_labels.txt"), 0.85);
  EXPECT_GT(accuracy(plain, dir / "pair" / "plain_labels.txt"), 0.85);
  const auto corr = nlohmann::json::parse(test::read_file(dir / "pair" / "correspondence.json"));
  EXPECT_GT(corr["inter_mesh_arcs"].get<int>(), 0);
  ASSERT_EQ(corr["parts"].size(), 3u);
  for (const auto& p : corr["parts"]) EXPECT_TRUE(p["matched"].get<bool>()) << p.dump();

  // Cross-validation inside the category (no model).
  r = run_graft("label eval --db " + q(dir / "train") + " --splits 1 --rounds 30 --json " + q(dir / "cv.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("eq5"), std::string::npos) << r.out;
  // Every test pair of the split, each of two distinct test meshes; their mean is the category's.
  const auto cv = nlohmann::json::parse(test::read_file(dir / "cv.json"));
  ASSERT_EQ(cv["categories"].size(), 1u);
  const auto& cat = cv["categories"].begin().value();
  ASSERT_GT(cat["pairs"].get<int>(), 0);
  ASSERT_EQ(cv["pairs"].size(), static_cast<std::size_t>(cat["pairs"].get<int>()));
  std::set<std::string> tested;
  for (const auto& m : cv["meshes"]) tested.insert(m["path"].get<std::string>());
  double mean = 0;
  for (const auto& p : cv["pairs"]) {
    EXPECT_EQ(p["split"], 1);
    EXPECT_NE(p["a"], p["b"]);
    EXPECT_TRUE(tested.count(p["a"].get<std::string>())) << p.dump();
    EXPECT_TRUE(tested.count(p["b"].get<std::string>())) << p.dump();
    mean += p["eq5"].get<double>() / static_cast<double>(cv["pairs"].size());
  }
  EXPECT_NEAR(mean, cat["eq5"].get<double>(), 1e-12);
}

TEST(CliLabel, ClearErrors) {
  const auto dir = test::temp_dir("cli_label_errors");
  for (int i = 0; i < 2; ++i) write_labeled(labeled_creature(50 + i), dir / "db" / ("c" + std::to_string(i) + ".off"));
  // Without context, as the version 1 file made from it below had none.
  auto r =
      run_graft("label train --db " + q(dir / "db") + " --out " + q(dir / "model.json") + " --rounds 20 --context off");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_TRUE(nlohmann::json::parse(test::read_file(dir / "model.json"))["context"].is_null());

  test::write_file(dir / "corrupt.json", "{\"format\": \"graft-label-model\", \"version\": 1, \"labels\": [");
  r = run_graft("label apply --model " + q(dir / "corrupt.json") + " " + q(dir / "db" / "c0.off") + " --out " +
                q(dir / "x.txt"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("error:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("corrupt.json"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "x.txt"));

  // A version 1 model (before the assignment classifier): it still labels one mesh; joint
  // labeling with it is an error naming the file.
  auto v1 = nlohmann::json::parse(test::read_file(dir / "model.json"));
  v1["version"] = 1;
  v1.erase("assignment");
  v1.erase("context");
  v1["energy"].erase("nu");
  test::write_file(dir / "v1.json", v1.dump());
  r = run_graft("label apply --model " + q(dir / "v1.json") + " " + q(dir / "db" / "c0.off") + " --out " +
                q(dir / "v1_labels.txt"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "v1_labels.txt"));
  r = run_graft("label pair --model " + q(dir / "v1.json") + " " + q(dir / "db" / "c0.off") + " " +
                q(dir / "db" / "c1.off") + " --out-dir " + q(dir / "v1_pair"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("error:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("v1.json"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("assignment classifier"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "v1_pair" / "correspondence.json"));

  // A mesh whose labels the model does not know.
  Mesh other = labeled_creature(60);
  Labels l = other.labels();
  l.names = {"tentacle", "head", "body"};
  other.set_labels(l);
  write_labeled(other, dir / "other" / "o.off");
  r = run_graft("label eval --model " + q(dir / "model.json") + " --db " + q(dir / "other"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("other labels"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("tentacle"), std::string::npos) << r.err;

  // `apply` and `pair` label bare meshes: labels beside the mesh, in another label space or not
  // even readable, are not theirs to read.
  test::write_file(dir / "other" / "p_labels.txt", "not a label file\n");
  fs::copy_file(dir / "other" / "o.off", dir / "other" / "p.off");
  r = run_graft("label pair --model " + q(dir / "model.json") + " " + q(dir / "other" / "o.off") + " " +
                q(dir / "other" / "p.off") + " --out-dir " + q(dir / "op_pair"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "op_pair" / "correspondence.json"));
  r = run_graft("label apply --model " + q(dir / "model.json") + " " + q(dir / "other" / "o.off") + " --out " +
                q(dir / "o_labels.txt"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "o_labels.txt"));
  r = run_graft("label apply --model " + q(dir / "model.json") + " " + q(dir / "other" / "p.off") + " --out " +
                q(dir / "p_labels.txt"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "p_labels.txt"));
}

// Real data: two PSB birds (the smallest category) train a model that labels another one.
TEST(CliLabel, LabelsAPsbBird) {
  const fs::path psb = test::psb_dir();
  if (psb.empty()) GTEST_SKIP() << "no PSB data in ../shared/data/psb";
  ASSERT_TRUE(fs::is_directory(psb / "Bird")) << psb;
  const auto dir = test::temp_dir("cli_label_psb");
  std::vector<fs::path> meshes;
  for (const auto& e : fs::directory_iterator(psb / "Bird"))
    if (e.path().extension() == ".off") meshes.push_back(e.path());
  std::sort(meshes.begin(), meshes.end());
  ASSERT_GE(meshes.size(), 4u);
  for (int i = 0; i < 2; ++i) {
    fs::create_directories(dir / "train");
    fs::copy_file(meshes[i], dir / "train" / meshes[i].filename());
    fs::copy_file(psb_labels_path(meshes[i]), dir / "train" / psb_labels_path(meshes[i]).filename());
  }
  auto r = run_graft("label train --db " + q(dir / "train") + " --out " + q(dir / "bird.json") +
                     " --rounds 60 --faces-per-mesh 1000");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  fs::copy_file(meshes[2], dir / "query.off");
  r = run_graft("label apply --model " + q(dir / "bird.json") + " " + q(dir / "query.off") + " --out " +
                q(dir / "query_labels.txt"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_GT(accuracy(load_mesh(meshes[2]), dir / "query_labels.txt"), 0.6);
}

}  // namespace
}  // namespace graft
