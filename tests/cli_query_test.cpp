// `graft query` and `graft eval retrieval` through the real executable.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <initializer_list>

#include "core/mesh/io.hpp"
#include "core/mesh/topology.hpp"
#include "tests/support/test_support.hpp"

namespace graft {
namespace {

using test::run_graft;

// Two spheres labeled by height bands, and an unlabeled one.
fs::path make_query_db(const std::string& name) {
  const auto dir = test::temp_dir(name);
  for (int i = 0; i < 2; ++i) {
    Surface s = test::icosphere(3 + i % 2);
    for (auto& p : s.vertices) p.z() *= 1.0 + 0.2 * i;
    Mesh m = Mesh::from_surface(s, "sphere");
    Labels l;
    l.names = {"cap", "middle", "base"};
    for (const Tri& t : s.faces) {
      const double z = s.vertices[t[0]].z() / (1.0 + 0.2 * i);
      l.face.push_back(z > 0.5 ? 0 : z > -0.5 ? 1 : 2);
    }
    m.set_labels(l);
    const fs::path p = dir / ("m" + std::to_string(i) + ".off");
    save_mesh(m, p);
    save_psb_labels(m.labels(), psb_labels_path(p));
  }
  save_mesh(Mesh::from_surface(test::icosphere(1)), dir / "plain.off");
  return dir;
}

using test::q;

TEST(CliQuery, WritesTheDocumentedJson) {
  const auto db = make_query_db("cli_query");
  const Mesh m0 = load_mesh(db / "m0.off");
  save_selection(m0.label_vertices(0), db / "sel.txt");
  const auto r = run_graft("query --db " + q(db) + " --mesh " + q(db / "m0.off") + " --selection " + q(db / "sel.txt") +
                           " --method heat --cache-dir " + q(db / "cache") + " --json " + q(db / "q.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(test::read_file(db / "q.json"));
  EXPECT_EQ(j["source"], (db / "m0.off").string());
  EXPECT_EQ(j["labels"], (std::vector<std::string>{"base", "cap", "middle"}));
  EXPECT_EQ(j["ellipsoid"]["center"].size(), 3u);
  EXPECT_EQ(j["ellipsoid"]["axes"].size(), 3u);
  EXPECT_GT(j["ellipsoid"]["evaluations"].get<int>(), 0);
  EXPECT_TRUE(j["timings_ms"].contains("fit"));
  EXPECT_TRUE(j["timings_ms"].contains("query"));
  // The store's opening, the threads' set-up within it.
  EXPECT_GE(j["timings_ms"]["prepare"].get<double>(), 0.0);
  EXPECT_GE(j["timings_ms"]["open"].get<double>(), j["timings_ms"]["prepare"].get<double>());
  // Every labeled mesh, the source included, in a stable (path) order.
  ASSERT_EQ(j["results"].size(), 2u);
  EXPECT_EQ(j["results"][0]["mesh"], (db / "m0.off").string());
  EXPECT_EQ(j["results"][1]["mesh"], (db / "m1.off").string());
  for (const auto& res : j["results"]) {
    ASSERT_GE(res["regions"].size(), 1u);
    EXPECT_GT(res["regions"][0]["area"].get<double>(), 0.0);
    EXPECT_GT(res["vertex_count"].get<int>(), 0);
    EXPECT_FALSE(res["selected"].empty());
  }
  EXPECT_NE(r.err.find("plain.off has no labels"), std::string::npos) << r.err;
}

// Results go to stdout and only there (CLI.md): a warning about a broken database mesh must not
// land in the JSON a script reads from stdout, and it is said once, on stderr.
TEST(CliQuery, WarningsGoToStderrAndTheJsonOnStdoutStaysJson) {
  const auto db = make_query_db("cli_query_stdout");
  test::write_file(db / "broken.off", "OFF\n3 1 0\n0 0 0\n");
  const Mesh m0 = load_mesh(db / "m0.off");
  save_selection(m0.label_vertices(0), db / "sel.txt");
  const auto r = run_graft("query --db " + q(db) + " --mesh " + q(db / "m0.off") + " --selection " + q(db / "sel.txt") +
                           " --method heat --cache-dir " + q(db / "cache"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  nlohmann::json j;
  ASSERT_NO_THROW(j = nlohmann::json::parse(r.out)) << r.out.substr(0, 400);
  EXPECT_EQ(j["results"].size(), 2u);
  const std::string named = (db / "broken.off").string();
  const auto first = r.err.find(named);
  ASSERT_NE(first, std::string::npos) << r.err;
  EXPECT_EQ(r.err.find(named, first + named.size()), std::string::npos) << "said twice:\n" << r.err;
  EXPECT_NE(r.err.find("truncated"), std::string::npos) << r.err;
}

TEST(CliQuery, BadInputsAreExitOneAndWriteNothing) {
  const auto db = make_query_db("cli_query_bad");
  const auto out = db / "never.json";
  const std::string base = " --method heat --cache-dir " + q(db / "cache") + " --json " + q(out);
  test::write_file(db / "empty.txt", "\n");
  test::write_file(db / "range.txt", "0\n999999\n");
  test::write_file(db / "ok.txt", "0\n1\n");
  struct Case {
    std::string args, message;
  } cases[] = {
      {"--db " + q(db) + " --mesh " + q(db / "m0.off") + " --selection " + q(db / "empty.txt"), "selection is empty"},
      {"--db " + q(db) + " --mesh " + q(db / "m0.off") + " --selection " + q(db / "range.txt"),
       "range.txt:2: vertex index 999999 is out of range"},
      {"--db " + q(db) + " --mesh " + q(db / "plain.off") + " --selection " + q(db / "ok.txt"), "has no labels"},
      {"--db " + q(db / "nothing") + " --mesh " + q(db / "m0.off") + " --selection " + q(db / "ok.txt"),
       "not a folder"},
  };
  for (const auto& c : cases) {
    const auto r = run_graft("query " + c.args + base);
    EXPECT_EQ(r.exit_code, 1) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find("error: "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out));
  }
  // A database whose only mesh is unlabeled.
  const auto lonely = test::temp_dir("cli_query_unlabeled_db");
  save_mesh(Mesh::from_surface(test::icosphere(1)), lonely / "plain.off");
  const auto r =
      run_graft("query --db " + q(lonely) + " --mesh " + q(db / "m0.off") + " --selection " + q(db / "ok.txt") + base);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no labeled mesh"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

double selected_area(const Mesh& m, const nlohmann::json& selected) {
  const auto area = vertex_areas(m);
  double a = 0.0;
  for (const auto& v : selected) a += area[v.get<std::size_t>()];
  return a;
}

// The default answer: on the other mesh, a region of the painted share of its area, listed in
// `ranked`; `--scale` shrinks it, `--extent ellipsoid` is the paper's q < 1.
TEST(CliQuery, AnswersAreSizedLikeThePaintedShare) {
  const auto db = make_query_db("cli_query_sized");
  const Mesh m0 = load_mesh(db / "m0.off"), m1 = load_mesh(db / "m1.off");
  // A few vertices around the top of the cap.
  std::vector<int> top;
  for (int v : m0.label_vertices(0)) {
    if (m0.tri().point(TriMesh::VertexHandle(v))[2] > 0.9) top.push_back(v);
  }
  ASSERT_GT(top.size(), 3u);
  save_selection(top, db / "top.txt");
  auto query = [&](const std::string& extra, const std::string& out) {
    const auto r =
        run_graft("query --db " + q(db) + " --mesh " + q(db / "m0.off") + " --selection " + q(db / "top.txt") +
                  " --method heat --cache-dir " + q(db / "cache") + " --json " + q(db / out) + extra);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return nlohmann::json::parse(test::read_file(db / out));
  };
  const auto j = query("", "sized.json");
  EXPECT_EQ(j["extent"], "share");
  const double share = j["painted_share"].get<double>();
  EXPECT_NEAR(share, selected_area(m0, nlohmann::json(top)) / surface_area(m0), 1e-9);
  ASSERT_EQ(j["ranked"].size(), 1u);  // the cap has one occurrence on m1; the source is not ranked
  EXPECT_EQ(j["ranked"][0]["mesh"], (db / "m1.off").string());
  EXPECT_NEAR(j["ranked"][0]["share"].get<double>(), share, 0.5 * share);
  const double full = selected_area(m1, j["results"][1]["selected"]);
  // The region is around the top of the cap.
  for (const auto& v : j["results"][1]["selected"]) {
    EXPECT_GT(m1.tri().point(TriMesh::VertexHandle(v.get<int>()))[2], 0.8);
  }
  const auto half = query(" --scale 0.5", "half.json");
  EXPECT_NEAR(selected_area(m1, half["results"][1]["selected"]), 0.5 * full, 0.25 * full);
  const auto paper = query(" --extent ellipsoid", "paper.json");
  EXPECT_EQ(paper["extent"], "ellipsoid");
  const auto bad = run_graft("query --db " + q(db) + " --mesh " + q(db / "m0.off") + " --selection " +
                             q(db / "top.txt") + " --method heat --cache-dir " + q(db / "cache") + " --scale 0");
  EXPECT_EQ(bad.exit_code, 2) << bad.err;
}

// The placement prior is the default answer's, and the JSON says where it ranked: the store's
// answers (the default path) are the in-memory index's (`--no-cache`) with it, vertex for vertex;
// `--placement-weight 0` turns it off and says so; a negative weight is refused by name.
TEST(CliQuery, ThePlacementPriorIsTheDefaultOnBothPathsAndSaysSo) {
  if (!test::have_default_db()) GTEST_SKIP() << "no default database";
  const fs::path db = GRAFT_DEFAULT_DB;
  const fs::path dir = test::temp_dir("cli_query_placement");
  const fs::path mesh = db / "biped" / "biped_00_lo.off";
  const Mesh m = load_mesh(mesh);
  // Two rings around a torso vertex: a disk, not a whole label (whole labels need no prior).
  std::vector<int> disk{m.label_vertices(m.labels().find("torso"))[0]};
  for (int ring = 0; ring < 2; ++ring) {
    std::vector<int> next = disk;
    for (int v : disk) {
      for (auto w : m.tri().vv_range(TriMesh::VertexHandle(v))) next.push_back(w.idx());
    }
    std::sort(next.begin(), next.end());
    next.erase(std::unique(next.begin(), next.end()), next.end());
    disk = next;
  }
  save_selection(disk, dir / "disk.txt");
  auto query = [&](const std::string& extra, const std::string& out) {
    const auto r = run_graft("query --db " + q(db) + " --mesh " + q(mesh) + " --selection " + q(dir / "disk.txt") +
                             " --method heat --cache-dir " + q(dir / "cache") + " --json " + q(dir / out) + extra);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return nlohmann::json::parse(test::read_file(dir / out));
  };
  const auto stored = query("", "stored.json");
  EXPECT_EQ(stored["placement"]["weight"], 2.0);
  EXPECT_EQ(stored["placement"]["cap"], 0.1);
  EXPECT_EQ(stored["placement"]["from"], "part");
  EXPECT_TRUE(stored["placement"]["applied"].get<bool>());
  // The seven other bipeds; a quadruped shares two labels with a biped (head, torso), too few to
  // lay one frame on the other.
  EXPECT_EQ(stored["placement"]["meshes"], 7);
  const auto memory = query(" --no-cache", "memory.json");
  EXPECT_EQ(memory["placement"], stored["placement"]);
  EXPECT_EQ(memory["results"], stored["results"]);
  EXPECT_EQ(memory["ranked"], stored["ranked"]);
  const auto off = query(" --placement-weight 0", "off.json");
  EXPECT_FALSE(off["placement"]["applied"].get<bool>());
  EXPECT_EQ(off["placement"]["meshes"], 0);
  EXPECT_NE(off["results"], stored["results"]) << "the prior changed no answer";
  const auto bad = run_graft("query --db " + q(db) + " --mesh " + q(mesh) + " --selection " + q(dir / "disk.txt") +
                             " --method heat --cache-dir " + q(dir / "cache") + " --placement-weight -1");
  EXPECT_EQ(bad.exit_code, 1) << bad.err;
  EXPECT_NE(bad.err.find("--placement-weight must be 0 or more"), std::string::npos) << bad.err;
}

// A selection on labels no database mesh has: the answer says so and retrieves nothing there.
TEST(CliQuery, LabelsNoOtherMeshHasRetrieveNothingAndSaySo) {
  const auto db = make_query_db("cli_query_foreign");
  const auto other = test::temp_dir("cli_query_foreign_mesh");
  Mesh wing = Mesh::from_surface(test::icosphere(2), "wing");
  Labels l;
  l.names = {"wing", "fuselage"};
  for (int f = 0; f < wing.num_faces(); ++f) l.face.push_back(f % 2);
  wing.set_labels(l);
  save_mesh(wing, other / "wing.off");
  save_psb_labels(wing.labels(), psb_labels_path(other / "wing.off"));
  save_selection({0, 1, 2}, other / "sel.txt");
  const auto r =
      run_graft("query --db " + q(db) + " --mesh " + q(other / "wing.off") + " --selection " + q(other / "sel.txt") +
                " --method heat --cache-dir " + q(db / "cache") + " --json " + q(other / "q.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("2 of 2 other meshes lack every label the selection lies on"), std::string::npos) << r.err;
  const auto j = nlohmann::json::parse(test::read_file(other / "q.json"));
  EXPECT_EQ(j["meshes_without_meaning"], 2);
  EXPECT_TRUE(j["ranked"].empty());
  for (const auto& res : j["results"]) {
    if (!res["is_source"].get<bool>()) {
      EXPECT_TRUE(res["selected"].empty()) << res["mesh"];
    }
  }
}

// The two ends of a painting through the executable: the whole mesh and one vertex each get an
// answer on the other mesh and a line saying what was understood.
TEST(CliQuery, WholeMeshAndOneVertexAnswerAndSaySo) {
  const auto db = make_query_db("cli_query_ends");
  const Mesh m0 = load_mesh(db / "m0.off"), m1 = load_mesh(db / "m1.off");
  std::vector<int> all;
  for (int v = 0; v < m0.num_vertices(); ++v) all.push_back(v);
  save_selection(all, db / "all.txt");
  save_selection({0}, db / "one.txt");
  auto query = [&](const std::string& sel, const std::string& out) {
    const auto r = run_graft("query --db " + q(db) + " --mesh " + q(db / "m0.off") + " --selection " + q(db / sel) +
                             " --method heat --cache-dir " + q(db / "cache") + " --json " + q(db / out));
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return std::make_pair(r.err, nlohmann::json::parse(test::read_file(db / out)));
  };
  const auto [all_err, all_json] = query("all.txt", "all.json");
  EXPECT_NE(all_err.find("the selection is the whole mesh"), std::string::npos) << all_err;
  EXPECT_EQ(all_json["results"][1]["selected"].size(), static_cast<std::size_t>(m1.num_vertices()));
  const auto [one_err, one_json] = query("one.txt", "one.json");
  EXPECT_NE(one_err.find("the selection is one vertex"), std::string::npos) << one_err;
  const auto& got = one_json["results"][1]["selected"];
  ASSERT_FALSE(got.empty());
  EXPECT_LT(selected_area(m1, got), 0.05 * surface_area(m1));
}

// `graft eval retrieval --protocol landmarks` on `db` (with `extra` flags), checked to exit 0 and
// to print `printed`; its JSON, whose per-radius figures of `column` are each checked to lie in
// [0, 1] for the keys `keys`.
nlohmann::json landmark_eval(const fs::path& db, const std::string& extra, const std::string& printed,
                             const std::string& column, std::initializer_list<const char*> keys) {
  const auto r =
      run_graft("eval retrieval --db " + q(db) + " --protocol landmarks --energy balanced --normalization max " +
                extra + " --method heat --cache-dir " + q(db / "cache") + " --json " + q(db / "eval.json"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find(printed), std::string::npos) << r.out;
  const auto j = nlohmann::json::parse(test::read_file(db / "eval.json"));
  const auto& per = j["per_radius"]["max"][column];
  for (const char* k : keys) {
    EXPECT_TRUE(per.contains(k)) << k << " " << per.dump();
    if (!per.contains(k)) continue;
    EXPECT_GE(per[k].get<double>(), 0.0);
    EXPECT_LE(per[k].get<double>(), 1.0);
  }
  return j;
}

// The landmark protocol through the executable: per radius IoU, hit rate, empty answers and
// distance, each a fraction in [0, 1]; the caps of the two spheres are tip parts.
TEST(CliEval, LandmarkProtocolReportsHitsAndEmptyAnswers) {
  const auto db = make_query_db("cli_eval_landmarks");
  const auto j = landmark_eval(db, "", "r=0.05/hit", "ellipsoid/balanced",
                               {"r=0.05", "r=0.1", "r=0.2", "r=0.05/hit", "r=0.05/empty"});
  const auto& per = j["per_radius"]["max"]["ellipsoid/balanced"];
  EXPECT_EQ(per["r=0.05/empty"].get<double>(), 0.0);
  // The poles (the tips of cap and base) are found on the other sphere; points on the equator are
  // not (a sphere has no preferred azimuth: nothing intrinsic can find them).
  const auto& at = j["scores"]["max"]["ellipsoid/balanced"]["cli_eval_landmarks"]["labels"];
  for (const char* k : {"r=0.1/at/tip:cap", "r=0.1/at/tip:base"}) {
    ASSERT_TRUE(at.contains(k)) << at.dump();
    EXPECT_GT(at[k].get<double>(), 0.5) << k;
  }
}

// The structural mode scored by the same protocol (`--structural`): its own column, every answer
// non-empty (a painted disk always has nodes, and every node is reached by the matching), and a
// clear refusal outside the landmark protocol.
TEST(CliEval, LandmarkProtocolScoresTheStructuralMode) {
  const auto db = make_query_db("cli_eval_structural");
  const auto j = landmark_eval(db, "--structural geodesic", "structural/geodesic", "structural/geodesic",
                               {"r=0.05", "r=0.1", "r=0.2", "r=0.05/hit", "r=0.2/hit"});
  const auto& per = j["per_radius"]["max"]["structural/geodesic"];
  for (const char* k : {"r=0.05/empty", "r=0.1/empty", "r=0.2/empty"}) EXPECT_EQ(per[k].get<double>(), 0.0) << k;
  EXPECT_GT(per["r=0.2"].get<double>(), 0.0);

  const auto bad = run_graft("eval retrieval --db " + q(db) + " --protocol part --structural geodesic --method heat " +
                             "--cache-dir " + q(db / "cache"));
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_NE(bad.err.find("--structural needs --protocol landmarks"), std::string::npos) << bad.err;
}

TEST(CliEval, RetrievalPrintsATableAndWritesScores) {
  const auto db = make_query_db("cli_eval");
  const auto r = run_graft("eval retrieval --db " + q(db) + " --method heat --cache-dir " + q(db / "cache") +
                           " --json " + q(db / "eval.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("ellipsoid/code/max"), std::string::npos) << r.out;
  const auto j = nlohmann::json::parse(test::read_file(db / "eval.json"));
  const double e = j["mean"]["max"]["ellipsoid/code"].get<double>();
  EXPECT_GT(e, 0.5);
  EXPECT_LE(e, 1.0);
}

}  // namespace
}  // namespace graft
