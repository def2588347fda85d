// `graft query` and `graft eval retrieval` through the real executable.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/mesh/io.hpp"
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
      {"--db " + q(db) + " --mesh " + q(db / "m0.off") + " --selection " + q(db / "range.txt"), "range.txt:2: vertex index 999999 is out of range"},
      {"--db " + q(db) + " --mesh " + q(db / "plain.off") + " --selection " + q(db / "ok.txt"), "has no labels"},
      {"--db " + q(db / "nothing") + " --mesh " + q(db / "m0.off") + " --selection " + q(db / "ok.txt"), "not a folder"},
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
  const auto r = run_graft("query --db " + q(lonely) + " --mesh " + q(db / "m0.off") + " --selection " + q(db / "ok.txt") + base);
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("no labeled mesh"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));
}

TEST(CliEval, RetrievalPrintsATableAndWritesScores) {
  const auto db = make_query_db("cli_eval");
  const auto r = run_graft("eval retrieval --db " + q(db) + " --method heat --cache-dir " + q(db / "cache") + " --json " +
                           q(db / "eval.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("ellipsoid/code/max"), std::string::npos) << r.out;
  const auto j = nlohmann::json::parse(test::read_file(db / "eval.json"));
  const double e = j["mean"]["max"]["ellipsoid/code"].get<double>();
  EXPECT_GT(e, 0.5);
  EXPECT_LE(e, 1.0);
}

}  // namespace
}  // namespace graft
