// `graft correspond generate|train|eval` and `graft correspond --source --target` through the
// real executable: a small FAUST-shaped split, a model trained in seconds, the map, and the bad
// inputs that must end in one error line with nothing written.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "core/mesh/io.hpp"
#include "tests/support/test_support.hpp"

namespace graft {
namespace {

using test::q;
using test::run_graft;

struct CorrespondSplitFixture {
  fs::path dir;
};

// One split for the whole suite (each ctest case is its own process, so a case pays only for the
// fixtures it uses): generating takes a few seconds, training the model below about 8 s of CPU.
const CorrespondSplitFixture& correspond_split_fixture() {
  static const CorrespondSplitFixture f = [] {
    CorrespondSplitFixture s;
    s.dir = test::temp_dir("cli_correspond_split");
    const auto g = run_graft("correspond generate --out " + q(s.dir / "split") + " --vertices 400");
    EXPECT_EQ(g.exit_code, 0) << g.err;
    return s;
  }();
  return f;
}

// An xyz model trained on the split for `steps` steps.
fs::path trained_correspond_model(int steps) {
  const auto& f = correspond_split_fixture();
  const fs::path model = f.dir / ("xyz_" + std::to_string(steps) + ".gcm");
  if (fs::exists(model)) return model;
  const auto t = run_graft("correspond train --db " + q(f.dir / "split" / "train") + " --out " + q(model) +
                           " --features xyz --steps " + std::to_string(steps) + " --lr 3e-3 --threads 1");
  EXPECT_EQ(t.exit_code, 0) << t.err;
  return model;
}

std::vector<int> read_correspond_map(const fs::path& p) {
  std::ifstream in(p);
  std::vector<int> m;
  int v;
  while (in >> v) m.push_back(v);
  return m;
}

TEST(CliCorrespond, SplitHasFaustShapeAndSharedConnectivity) {
  const auto& f = correspond_split_fixture();
  const auto manifest = nlohmann::json::parse(test::read_file(f.dir / "split" / "split.json"));
  EXPECT_EQ(manifest["shapes"].size(), 100u);
  int train = 0, test_count = 0;
  for (const auto& e : fs::directory_iterator(f.dir / "split" / "train")) train += e.path().extension() == ".off";
  for (const auto& e : fs::directory_iterator(f.dir / "split" / "test")) test_count += e.path().extension() == ".off";
  EXPECT_EQ(train, 80);
  EXPECT_EQ(test_count, 20);
  const Mesh a = load_mesh(f.dir / "split" / "train" / "shape_000.off");
  const Mesh b = load_mesh(f.dir / "split" / "test" / "shape_099.off");
  ASSERT_EQ(a.num_vertices(), b.num_vertices());
  const Surface sa = a.to_surface(), sb = b.to_surface();
  EXPECT_EQ(sa.faces, sb.faces);
  // Another body in another pose: the vertices moved.
  double moved = 0;
  for (int v = 0; v < sa.num_vertices(); ++v) moved = std::max(moved, (sa.vertices[v] - sb.vertices[v]).norm());
  EXPECT_GT(moved, 0.1);
}

TEST(CliCorrespond, TrainsLogsAndMapsATestShapeOntoTheReference) {
  const auto& f = correspond_split_fixture();
  const fs::path model = trained_correspond_model(80);
  ASSERT_TRUE(fs::is_regular_file(model));
  const auto log = nlohmann::json::parse(test::read_file(fs::path(model.string() + ".log.json")));
  const auto& steps = log["steps"];
  ASSERT_EQ(steps.size(), 80u);
  double first = 0, last = 0;
  for (int i = 0; i < 10; ++i)
    first += steps[i]["classification"].get<double>(),
        last += steps[steps.size() - 1 - i]["classification"].get<double>();
  // Measured: 5.89 -> 4.20 over 80 steps (a factor 1.40).
  EXPECT_GT(first / last, 1.25) << first / 10 << " -> " << last / 10;
  EXPECT_FALSE(fs::exists(model.string() + ".checkpoint"));

  const fs::path out = f.dir / "map.txt", json = f.dir / "map.json";
  const fs::path source = f.dir / "split" / "test" / "shape_085.off";
  const fs::path target = f.dir / "split" / "train" / "shape_000.off";
  const auto r = run_graft("correspond --source " + q(source) + " --target " + q(target) + " --out " + q(out) +
                           " --model " + q(model) + " --json " + q(json));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::vector<int> map = read_correspond_map(out);
  const int n = load_mesh(source).num_vertices();
  ASSERT_EQ(static_cast<int>(map.size()), n);
  // Ground truth: the identity (one connectivity). Share exactly right, and within 2 edges'
  // worth of distance on the target.
  const Surface t = load_mesh(target).to_surface();
  double mean_edge = 0;
  for (const Tri& tr : t.faces) mean_edge += (t.vertices[tr[0]] - t.vertices[tr[1]]).norm();
  mean_edge /= t.num_faces();
  int exact = 0, near = 0;
  for (int v = 0; v < n; ++v) {
    ASSERT_GE(map[v], 0);
    ASSERT_LT(map[v], n);
    exact += map[v] == v;
    near += (t.vertices[map[v]] - t.vertices[v]).norm() <= 2 * mean_edge;
  }
  // Measured after 80 steps: 35% within two mean edges (3% exact); the thresholds only say that
  // the command learned and the map carries it (docs/CORRESPONDENCE.md has the real recipe).
  EXPECT_GT(static_cast<double>(near) / n, 0.25) << "exact " << exact << " near " << near << " of " << n;
  const auto j = nlohmann::json::parse(test::read_file(json));
  for (const char* k : {"features", "network", "assignment", "refinement", "total"})
    EXPECT_GE(j["timings_ms"][k].get<double>(), 0.0) << k;
  EXPECT_EQ(j["model"], model.string());
  EXPECT_EQ(j["source_vertices"], n);

  const fs::path scores = f.dir / "eval.json";
  const auto e = run_graft("correspond eval --model " + q(model) + " --db " + q(f.dir / "split" / "test") + " --json " +
                           q(scores));
  ASSERT_EQ(e.exit_code, 0) << e.err;
  const auto s = nlohmann::json::parse(test::read_file(scores));
  EXPECT_EQ(s["meshes"], 20);
  EXPECT_GE(s["lap_refined"]["within_0.25"].get<double>(), s["lap_refined"]["zero_error"].get<double>());
}

void expect_correspond_refused(const std::string& args, const fs::path& out, const std::string& says) {
  const auto r = run_graft(args);
  EXPECT_EQ(r.exit_code, 1) << args << "\n" << r.err;
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  EXPECT_NE(r.err.find(says), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_FALSE(fs::exists(out)) << out;
}

TEST(CliCorrespond, RefusesBadModelsHugeMeshesAndMissingLabels) {
  const auto& f = correspond_split_fixture();
  const fs::path model = trained_correspond_model(2);  // any valid model file will do
  const fs::path dir = test::temp_dir("cli_correspond_bad");
  const fs::path a = f.dir / "split" / "test" / "shape_080.off";
  const fs::path b = f.dir / "split" / "train" / "shape_000.off";
  const fs::path out = dir / "map.txt";
  const std::string pair = "correspond --source " + q(a) + " --target " + q(b) + " --out " + q(out) + " --json " +
                           q(dir / "map.json") + " --model ";
  const std::string bytes = test::read_file(model);
  test::write_file(dir / "truncated.gcm", bytes.substr(0, bytes.size() - 100));
  expect_correspond_refused(pair + q(dir / "truncated.gcm"), out, "checksum");
  std::string other = bytes;
  other[8] = 9;
  test::write_file(dir / "v9.gcm", other);
  expect_correspond_refused(pair + q(dir / "v9.gcm"), out, "version 9");

  // 16 times the reference's vertices (two 1-to-4 subdivisions).
  const Surface big = test::midpoint_subdivide(test::midpoint_subdivide(load_mesh(a).to_surface()));
  save_mesh(Mesh::from_surface(big), dir / "big.off");
  expect_correspond_refused(
      "correspond --source " + q(dir / "big.off") + " --target " + q(b) + " --out " + q(out) + " --model " + q(model),
      out, "times the model's reference");

  // A label-distance model and a mesh without labels.
  const fs::path labels_model = dir / "labels.gcm";
  const auto t = run_graft("correspond train --db " + q(f.dir / "split" / "train") + " --out " + q(labels_model) +
                           " --steps 3 --threads 1");
  ASSERT_EQ(t.exit_code, 0) << t.err;
  save_mesh(load_mesh(a), dir / "bare.off");  // no _labels.txt beside it
  expect_correspond_refused("correspond --source " + q(dir / "bare.off") + " --target " + q(b) + " --out " + q(out) +
                                " --model " + q(labels_model),
                            out, "no labels");
}

// libtorch lives in the module libgraft_torch.so (core/correspond/network_backend.hpp): a command
// that makes no network does not load it (the dynamic loader's own log says what it maps), one
// that trains does, and without the module the network's commands end in one error line naming it.
TEST(CliCorrespond, LoadsLibtorchOnlyForTheNetwork) {
  const auto& f = correspond_split_fixture();
  const fs::path dir = test::temp_dir("cli_correspond_module");
  const std::string train =
      "correspond train --db " + q(f.dir / "split" / "train") + " --features xyz --steps 1 --threads 1 --out ";
  ::setenv("LD_DEBUG", "files", 1);
  const auto version = run_graft("--version");
  const auto trained = run_graft(train + q(dir / "one_step.gcm"));
  ::unsetenv("LD_DEBUG");
  ASSERT_EQ(version.exit_code, 0) << version.err;
  ASSERT_NE(version.err.find("file="), std::string::npos) << "the loader's log is missing: " << version.err;
  EXPECT_EQ(version.err.find("libtorch"), std::string::npos) << version.err;
  ASSERT_EQ(trained.exit_code, 0) << trained.err.substr(0, 4000);
  EXPECT_NE(trained.err.find("libgraft_torch.so"), std::string::npos);
  EXPECT_NE(trained.err.find("libtorch_cpu"), std::string::npos);
  EXPECT_TRUE(fs::exists(dir / "one_step.gcm"));

  ::setenv("GRAFT_TORCH_MODULE", (dir / "nowhere" / "libgraft_torch.so").c_str(), 1);
  expect_correspond_refused(train + q(dir / "refused.gcm"), dir / "refused.gcm", "cannot load libgraft_torch.so");
  ::unsetenv("GRAFT_TORCH_MODULE");
}

// --resume continues a checkpoint's step count and loss log (here a finished 2-step model put
// where the checkpoint goes, so without Adam's state: a warning, not an error); a checkpoint of
// another network is one error line, and no model is written. A finished model with no checkpoint
// beside it is trained further.
TEST(CliCorrespond, ResumesACheckpointAndRefusesAnotherNetworks) {
  const auto& f = correspond_split_fixture();
  const fs::path model = trained_correspond_model(2);
  const fs::path dir = test::temp_dir("cli_correspond_resume");
  const std::string train = "correspond train --db " + q(f.dir / "split" / "train") + " --features xyz --threads 1 ";
  fs::copy_file(model, dir / "r.gcm.checkpoint");
  // Another rate than the checkpoint's 3e-3: a run that ignored the checkpoint would log another
  // loss at step 2.
  const auto r = run_graft(train + "--out " + q(dir / "r.gcm") + " --steps 4 --lr 1e-3 --resume");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE((r.out + r.err).find("Adam's moments restart"), std::string::npos) << r.out << r.err;
  // Steps 1-2 are the checkpoint's log (its losses), 3-4 the resumed run's.
  const auto log = nlohmann::json::parse(test::read_file(dir / "r.gcm.log.json"));
  const auto before = nlohmann::json::parse(test::read_file(model.string() + ".log.json"));
  ASSERT_EQ(log["steps"].size(), 4u);
  ASSERT_EQ(before["steps"].size(), 2u);
  for (int i = 0; i < 2; ++i) EXPECT_EQ(log["steps"][i], before["steps"][i]) << i;
  EXPECT_EQ(log["steps"][3]["step"], 4);
  EXPECT_FALSE(fs::exists(dir / "r.gcm.checkpoint"));

  // A finished model, no checkpoint: --resume trains it further (2 steps on to 3).
  fs::copy_file(model, dir / "f.gcm");
  const auto more = run_graft(train + "--out " + q(dir / "f.gcm") + " --steps 3 --resume");
  ASSERT_EQ(more.exit_code, 0) << more.err;
  EXPECT_NE((more.out + more.err).find("a finished model; Adam's moments restart"), std::string::npos) << more.err;
  const auto further = nlohmann::json::parse(test::read_file(dir / "f.gcm.log.json"));
  ASSERT_EQ(further["steps"].size(), 3u);
  for (int i = 0; i < 2; ++i) EXPECT_EQ(further["steps"][i], before["steps"][i]) << i;
  EXPECT_EQ(further["steps"][2]["step"], 3);
  EXPECT_NE(test::read_file(dir / "f.gcm"), test::read_file(model));
  // Asking a finished model for no more steps than it has is refused, and the model kept.
  const std::string kept = test::read_file(dir / "f.gcm");
  const auto none = run_graft(train + "--out " + q(dir / "f.gcm") + " --steps 3 --resume");
  EXPECT_EQ(none.exit_code, 1);
  EXPECT_NE(none.err.find("already trained for 3 steps"), std::string::npos) << none.err;
  EXPECT_EQ(test::read_file(dir / "f.gcm"), kept);

  fs::copy_file(model, dir / "m.gcm.checkpoint");
  expect_correspond_refused(train + "--out " + q(dir / "m.gcm") + " --steps 4 --resume --architecture multi",
                            dir / "m.gcm", "the checkpoint's network differs");
}

}  // namespace
}  // namespace graft
