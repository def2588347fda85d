// `graft reeb`, `graft match` and `graft eval structure` through the real executable.
#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>

#include "core/mesh/io.hpp"
#include "core/structure/match.hpp"
#include "core/synth/shapes.hpp"
#include "tests/support/structure_fixtures.hpp"
#include "tests/support/test_support.hpp"

namespace graft {
namespace {

using test::q;
using test::run_graft;

fs::path save_surface(const Surface& s, const fs::path& path) {
  save_mesh(Mesh::from_surface(s), path);
  return path;
}

fs::path save_creature(int variant, const fs::path& path) {
  const auto star = test::labeled_star(variant);
  Mesh m = Mesh::from_surface(star.surface);
  m.set_labels(star.labels);
  save_mesh(m, path);
  save_psb_labels(m.labels(), psb_labels_path(path));
  return path;
}

nlohmann::json reeb_json(const fs::path& mesh, const std::string& extra, int* exit_code, std::string* err) {
  const fs::path out = mesh.parent_path() / (mesh.stem().string() + "_reeb.json");
  const auto r = run_graft("reeb " + q(mesh) + " --json " + q(out) + " " + extra);
  *exit_code = r.exit_code;
  *err = r.err;
  return r.exit_code == 0 ? nlohmann::json::parse(test::read_file(out)) : nlohmann::json();
}

// The graph cache through the executable: a second run reads the entry (the same graph), a
// corrupted entry is recomputed and written again, --no-cache neither reads nor writes.
TEST(CliStructure, ReebGraphsAreCachedAndACorruptEntryIsRecomputed) {
  const auto dir = test::temp_dir("cli_reeb_cache");
  const auto mesh = save_surface(test::capsule(), dir / "capsule.off");
  const fs::path cache = dir / "cache";
  int code = 0;
  std::string err;
  const std::string flags = "--cache-dir " + q(cache);
  const auto first = reeb_json(mesh, flags, &code, &err);
  ASSERT_EQ(code, 0) << err;
  EXPECT_FALSE(first["cached"].get<bool>());
  std::vector<fs::path> entries;
  for (const auto& e : fs::directory_iterator(cache)) entries.push_back(e.path());
  ASSERT_EQ(entries.size(), 1u);
  EXPECT_EQ(entries[0].extension(), ".greeb");
  const auto second = reeb_json(mesh, flags, &code, &err);
  ASSERT_EQ(code, 0) << err;
  EXPECT_TRUE(second["cached"].get<bool>());
  EXPECT_EQ(second["nodes"], first["nodes"]);
  EXPECT_EQ(second["arcs"], first["arcs"]);
  const std::string good = test::read_file(entries[0]);
  std::string bad = good;
  bad[bad.size() / 2] ^= 0x21;
  test::write_file(entries[0], bad);
  const auto third = reeb_json(mesh, flags, &code, &err);
  ASSERT_EQ(code, 0) << err;
  EXPECT_FALSE(third["cached"].get<bool>());
  EXPECT_EQ(third["nodes"], first["nodes"]);
  const auto fourth = reeb_json(mesh, flags, &code, &err);  // the entry was written again
  ASSERT_EQ(code, 0) << err;
  EXPECT_TRUE(fourth["cached"].get<bool>());
  fs::remove_all(cache);
  const auto off = reeb_json(mesh, flags + " --no-cache", &code, &err);
  ASSERT_EQ(code, 0) << err;
  EXPECT_FALSE(off["cached"].get<bool>());
  EXPECT_FALSE(fs::exists(cache));
  // match reports which graph came from the cache.
  const auto r =
      run_graft("match --source " + q(mesh) + " --target " + q(mesh) + " --json " + q(dir / "m.json") + " " + flags);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto m = nlohmann::json::parse(test::read_file(dir / "m.json"));
  EXPECT_FALSE(m["cached"]["source"].get<bool>());
  EXPECT_TRUE(m["cached"]["target"].get<bool>()) << "the source's graph, stored a moment before";
}

TEST(CliStructure, ReebWritesNodesArcsAndTimings) {
  const auto dir = test::temp_dir("cli_reeb");
  const auto mesh = save_surface(test::capsule(), dir / "capsule.off");
  int code = 0;
  std::string err;
  const auto j = reeb_json(mesh, "--collapse-chains", &code, &err);
  ASSERT_EQ(code, 0) << err;
  ASSERT_EQ(j["nodes"].size(), 3u);
  ASSERT_EQ(j["arcs"].size(), 2u);
  std::size_t faces = 0;
  for (const auto& n : j["nodes"]) {
    EXPECT_EQ(n["range"].size(), 2u);
    EXPECT_LE(n["range"][0].get<double>(), n["range"][1].get<double>());
    EXPECT_GT(n["area"].get<double>(), 0.0);
    EXPECT_FALSE(n["descriptor"].empty());
    faces += n["faces"].size();
  }
  EXPECT_EQ(static_cast<int>(faces), j["faces_total"].get<int>());
  for (const char* key : {"function", "graph", "descriptor", "total"})
    EXPECT_TRUE(j["timings_ms"].contains(key)) << key;
  EXPECT_EQ(j["arcs"][0]["from"], 0);
}

TEST(CliStructure, GenusComponentsAndPlateauGiveGraphsOrWarnings) {
  const auto dir = test::temp_dir("cli_reeb_topology");
  int code = 0;
  std::string err;
  const auto torus = reeb_json(save_surface(synth::bumpy_torus(40, 12), dir / "torus.off"), "", &code, &err);
  ASSERT_EQ(code, 0) << err;
  EXPECT_GE(torus["nodes"].size(), 2u);

  Surface two = test::icosphere(2);
  const Surface other = test::icosphere(2, 0.5);
  const int offset = two.num_vertices();
  for (const Vec3& p : other.vertices) two.vertices.push_back(p + Vec3(4, 0, 0));
  for (const Tri& t : other.faces) two.faces.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  const auto parts = reeb_json(save_surface(two, dir / "two.off"), "--function geodesic", &code, &err);
  ASSERT_EQ(code, 0) << err;
  EXPECT_GE(parts["nodes"].size(), 2u);

  const auto sphere =
      reeb_json(save_surface(test::icosphere(3), dir / "sphere.off"), "--function centroid", &code, &err);
  ASSERT_EQ(code, 0) << err;
  EXPECT_EQ(sphere["nodes"].size(), 1u);
  EXPECT_TRUE(sphere["plateau"].get<bool>());
  EXPECT_NE(err.find("warning: "), std::string::npos);
  EXPECT_NE(err.find("plateau"), std::string::npos) << err;
}

TEST(CliStructure, BrokenInputIsAClearError) {
  const auto dir = test::temp_dir("cli_reeb_broken");
  test::write_file(dir / "broken.off", "OFF\n3 1 0\n0 0 0\n1 0\n");
  auto r = run_graft("reeb " + q(dir / "broken.off") + " --json " + q(dir / "o.json"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_EQ(r.err.rfind("error: ", 0), 0u) << r.err;
  EXPECT_FALSE(fs::exists(dir / "o.json"));
  r = run_graft("reeb " + q(dir / "missing.off") + " --json " + q(dir / "o.json"));
  EXPECT_EQ(r.exit_code, 1);
  r = run_graft("reeb " + q(dir / "broken.off") + " --json " + q(dir / "o.json") + " --function height");
  EXPECT_EQ(r.exit_code, 2);  // usage
  r = run_graft("match --source " + q(dir / "broken.off") + " --target " + q(dir / "broken.off") + " --json " +
                q(dir / "m.json"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("broken.off"), std::string::npos) << r.err;
}

TEST(CliStructure, TransferNeedsLabelsOnTheTarget) {
  const auto dir = test::temp_dir("cli_match_nolabels");
  const auto a = save_creature(1, dir / "a.off");
  const auto b = save_surface(test::labeled_star(2).surface, dir / "b.off");
  const auto r = run_graft("match --source " + q(a) + " --target " + q(b) + " --json " + q(dir / "m.json") +
                           " --transfer-labels " + q(dir / "out_labels.txt"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("error: "), std::string::npos);
  EXPECT_NE(r.err.find("no labels"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "out_labels.txt"));
  EXPECT_FALSE(fs::exists(dir / "m.json"));
  // Without the transfer, no labels are needed.
  EXPECT_EQ(run_graft("match --source " + q(a) + " --target " + q(b) + " --json " + q(dir / "m.json")).exit_code, 0);
}

TEST(CliStructure, MatchTransfersLabelsWithoutReadingTheSourcesOwn) {
  const auto dir = test::temp_dir("cli_match");
  const auto a = save_creature(4, dir / "a.off");
  const auto b = save_creature(5, dir / "b.off");
  // A's own label file is broken: were it read, the command would fail.
  test::write_file(dir / "a_labels.txt", "head\n999999\n");
  const auto labels_out = dir / "a_from_b_labels.txt";
  const auto r = run_graft("match --source " + q(a) + " --target " + q(b) + " --json " + q(dir / "m.json") +
                           " --transfer-labels " + q(labels_out));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(test::read_file(dir / "m.json"));
  for (const char* key : {"reeb_source", "reeb_target", "match"}) EXPECT_TRUE(j["timings_ms"].contains(key)) << key;
  ASSERT_FALSE(j["pairs"].empty());
  for (const auto& p : j["pairs"]) {
    EXPECT_FALSE(p["source_faces"].empty());
    EXPECT_FALSE(p["target_faces"].empty());
    EXPECT_TRUE(p.contains("cost"));
  }
  LoadOptions no_labels;
  no_labels.load_labels = false;
  const Mesh am = load_mesh(a, no_labels);
  const Labels got = read_psb_labels(labels_out, am.num_faces());
  const Labels truth = test::labeled_star(4).labels;
  EXPECT_GT(structure::labeled_area_share(am, got, truth), 0.7);  // measured 0.79
}

TEST(CliStructure, EvalStructureScoresDevAndTestPairs) {
  const auto db = test::temp_dir("cli_eval_structure");
  fs::create_directories(db / "Blob");
  for (int i = 1; i <= 4; ++i) save_creature(10 + i, db / "Blob" / (std::to_string(i) + ".off"));
  const auto r = run_graft("eval structure --db " + q(db) + " --json " + q(db / "e.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(test::read_file(db / "e.json"));
  ASSERT_EQ(j["categories"].size(), 4u);  // dev and test, two functions
  for (const auto& c : j["categories"]) {
    EXPECT_EQ(c["pairs"], 2);                     // two meshes a split, both orders
    EXPECT_GT(c["accuracy"].get<double>(), 0.7);  // measured 0.80-0.92 on these stars
    EXPECT_TRUE(c.contains("accuracy_geometry_only"));
    EXPECT_GE(c["decomposition_bound"].get<double>(), c["accuracy"].get<double>() - 1e-9);
  }
  EXPECT_EQ(j["pairs"].size(), 8u);
  EXPECT_EQ(run_graft("eval structure --db " + q(db / "none")).exit_code, 1);
}

TEST(CliStructure, StructuralQueryFindsThePaintedArmsElsewhere) {
  const auto dir = test::temp_dir("cli_query_structural");
  fs::create_directories(dir / "db");
  // No labels anywhere: the structural mode needs none.
  const auto a = save_surface(test::labeled_star(21).surface, dir / "a.off");
  save_surface(test::labeled_star(22).surface, dir / "db" / "b.off");
  save_surface(test::labeled_star(23).surface, dir / "db" / "c.off");
  const Mesh am = load_mesh(a);
  std::string sel;
  for (int v = 0; v < am.num_vertices(); ++v) {
    const auto& p = am.tri().point(TriMesh::VertexHandle(v));
    if (p.norm() > 0.8) sel += std::to_string(v) + "\n";  // the four arms' ends
  }
  test::write_file(dir / "sel.txt", sel);
  const auto r = run_graft("query --mode structural --db " + q(dir / "db") + " --mesh " + q(a) + " --selection " +
                           q(dir / "sel.txt") + " --json " + q(dir / "q.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(test::read_file(dir / "q.json"));
  EXPECT_EQ(j["mode"], "structural");
  EXPECT_FALSE(j["painted_nodes"].empty());
  ASSERT_EQ(j["results"].size(), 2u);
  for (const auto& res : j["results"]) {
    const Mesh m = load_mesh(res["mesh"].get<std::string>());
    ASSERT_FALSE(res["selected"].empty()) << res["mesh"];
    double mean = 0;
    for (int v : res["selected"]) mean += m.tri().point(TriMesh::VertexHandle(v)).norm();
    mean /= static_cast<double>(res["selected"].size());
    EXPECT_GT(mean, 0.6) << res["mesh"];  // arm ends, not the body (within 0.45 of the centre)
    EXPECT_GE(res["regions"].size(), 2u);
  }
  EXPECT_TRUE(j["timings_ms"].contains("match"));
  EXPECT_EQ(run_graft("query --mode structural --db " + q(dir / "none") + " --mesh " + q(a) + " --selection " +
                      q(dir / "sel.txt"))
                .exit_code,
            1);
}

// A painted head tip: its Reeb node is a leaf that the common subgraph need not take (on the
// generated bipeds it takes none), and the extended matching still answers on every mesh.
TEST(CliStructure, APaintedTipAnswersOnEveryMesh) {
  if (!test::have_default_db()) GTEST_SKIP() << "no default database";
  const fs::path db = fs::path(GRAFT_DEFAULT_DB);
  const fs::path mesh = db / "biped" / "biped_00_lo.off";
  const auto dir = test::temp_dir("cli_query_structural_tip");
  const Mesh m = load_mesh(mesh);
  std::vector<int> order(m.num_vertices());
  for (int v = 0; v < m.num_vertices(); ++v) order[v] = v;
  auto height = [&](int v) { return m.tri().point(TriMesh::VertexHandle(v))[1]; };
  std::sort(order.begin(), order.end(), [&](int x, int y) { return height(x) > height(y); });
  std::string sel;
  for (int k = 0; k < 30; ++k) sel += std::to_string(order[k]) + "\n";
  test::write_file(dir / "sel.txt", sel);
  const auto r = run_graft("query --mode structural --db " + q(db) + " --mesh " + q(mesh) + " --selection " +
                           q(dir / "sel.txt") + " --cache-dir " + q(dir / "cache") + " --json " + q(dir / "q.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(test::read_file(dir / "q.json"));
  ASSERT_GE(j["results"].size(), 2u);
  for (const auto& res : j["results"]) EXPECT_FALSE(res["selected"].empty()) << res["mesh"];
}

TEST(CliStructure, PsbHumansTransferLabels) {
  const fs::path psb = test::psb_dir();
  if (psb.empty()) GTEST_SKIP() << "no ../shared PSB data";
  const auto dir = test::temp_dir("cli_match_psb");
  const auto out = dir / "h_labels.txt";
  const auto r = run_graft("match --source " + q(psb / "Human" / "1.off") + " --target " + q(psb / "Human" / "3.off") +
                           " --json " + q(dir / "m.json") + " --transfer-labels " + q(out));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  LoadOptions lo;
  lo.require_labels = true;
  const Mesh a = load_mesh(psb / "Human" / "1.off", lo);
  const double share = structure::labeled_area_share(a, read_psb_labels(out, a.num_faces()), a.labels());
  std::cout << "Human 1 from Human 3: " << share << "\n";
  EXPECT_GT(share, 0.7);  // measured 0.80 (docs/STRUCTURE.md)
}

TEST(CliStructure, PsbNodesTakeLabelsFromTheirCheapestTargetNode) {
  // Human 1 labeled from Human 7: the two graphs cut the bodies in different numbers of bands, so
  // the one-to-one matching must pair some of 1's nodes with nodes elsewhere on 7; each node's
  // cheapest target under the orientation puts them back (0.64 of the area right with
  // --no-cheapest, 0.83 without, when written).
  const fs::path psb = test::psb_dir();
  if (psb.empty()) GTEST_SKIP() << "no ../shared PSB data";
  const auto dir = test::temp_dir("cli_match_cheapest");
  LoadOptions lo;
  lo.require_labels = true;
  const Mesh a = load_mesh(psb / "Human" / "1.off", lo);
  double share[2] = {0, 0};
  for (int paired = 0; paired < 2; ++paired) {
    const auto out = dir / (paired ? "paired_labels.txt" : "cheapest_labels.txt");
    const auto r =
        run_graft("match --source " + q(psb / "Human" / "1.off") + " --target " + q(psb / "Human" / "7.off") +
                  " --json " + q(dir / "m.json") + " --transfer-labels " + q(out) + (paired ? " --no-cheapest" : ""));
    ASSERT_EQ(r.exit_code, 0) << r.err;
    share[paired] = structure::labeled_area_share(a, read_psb_labels(out, a.num_faces()), a.labels());
  }
  std::cout << "Human 1 from Human 7: " << share[0] << " cheapest, " << share[1] << " paired\n";
  EXPECT_GT(share[0], 0.75);
  EXPECT_GT(share[0], share[1] + 0.1);
  const auto j = nlohmann::json::parse(test::read_file(dir / "m.json"));
  EXPECT_EQ(j["cheapest_target_nodes"].size(), j["source_nodes"].get<std::size_t>());
}

}  // namespace
}  // namespace graft
