// `graft index` and `graft descriptor` through the real executable.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sstream>

#include "core/mesh/io.hpp"
#include "tests/support/test_support.hpp"

namespace graft {
namespace {

using test::run_graft;

fs::path make_descriptor_db(const std::string& name) {
  const auto dir = test::temp_dir(name);
  for (int i = 0; i < 2; ++i) {
    Surface s = test::icosphere(2 + i);
    Mesh m = Mesh::from_surface(s, "sphere");
    Labels l;
    l.names = {"head", i ? "Torso" : "torso"};
    for (const Tri& t : s.faces) l.face.push_back(s.vertices[t[0]].z() > 0.3 ? 0 : 1);
    m.set_labels(l);
    const fs::path p = dir / ("m" + std::to_string(i) + ".off");
    save_mesh(m, p);
    save_psb_labels(m.labels(), psb_labels_path(p));
  }
  save_mesh(Mesh::from_surface(test::icosphere(1)), dir / "unlabeled.off");
  return dir;
}

TEST(CliIndex, WritesJsonWithCountsLabelsAndTimings) {
  const auto db = make_descriptor_db("cli_index");
  const auto out = test::temp_dir("cli_index_out");
  const auto r = run_graft("index --db '" + db.string() + "' --method heat --cache-dir '" + (out / "cache").string() +
                           "' --json '" + (out / "index.json").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("unlabeled.off has no labels"), std::string::npos) << r.err;
  const auto j = nlohmann::json::parse(test::read_file(out / "index.json"));
  EXPECT_EQ(j["labeled"], 2);
  EXPECT_EQ(j["unlabeled"], 1);
  EXPECT_EQ(j["label_space"], (std::vector<std::string>{"head", "torso"}));
  ASSERT_EQ(j["meshes"].size(), 3u);
  EXPECT_EQ(j["meshes"][0]["vertex_count"], 66);
  EXPECT_EQ(j["meshes"][0]["labels"], (std::vector<std::string>{"head", "torso"}));
  EXPECT_TRUE(j["meshes"][0]["timings_ms"].contains("descriptor"));
}

TEST(CliIndex, BadFolderIsExitOne) {
  const auto r = run_graft("index --db /nonexistent/graft/db");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("error: /nonexistent/graft/db: not a folder"), std::string::npos) << r.err;
  EXPECT_EQ(run_graft("index").exit_code, 2);  // --db is required: usage error
}

TEST(CliDescriptor, WritesOneRowPerVertexWithAHeader) {
  const auto db = make_descriptor_db("cli_desc");
  const auto csv = db / "d.csv";
  const auto r = run_graft("descriptor '" + (db / "m0.off").string() + "' --no-cache --out '" + csv.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  std::istringstream in(test::read_file(csv));
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "head,torso");
  int rows = 0, zeros = 0;
  while (std::getline(in, line)) {
    ++rows;
    if (line.rfind("0,", 0) == 0) ++zeros;
  }
  EXPECT_EQ(rows, 66);
  EXPECT_GT(zeros, 0);
  // Normalized: every value at most 1.
  const auto rn =
      run_graft("descriptor '" + (db / "m0.off").string() + "' --no-cache --normalized --out '" + csv.string() + "'");
  ASSERT_EQ(rn.exit_code, 0) << rn.err;
  std::istringstream nin(test::read_file(csv));
  std::getline(nin, line);
  double largest = 0;
  while (std::getline(nin, line)) {
    std::istringstream cells(line);
    std::string c;
    while (std::getline(cells, c, ',')) largest = std::max(largest, std::stod(c));
  }
  EXPECT_DOUBLE_EQ(largest, 1.0);
}

TEST(CliDescriptor, UnlabeledOrBrokenInputIsExitOneAndWritesNothing) {
  const auto db = make_descriptor_db("cli_desc_bad");
  const auto csv = db / "never.csv";
  auto r = run_graft("descriptor '" + (db / "unlabeled.off").string() + "' --out '" + csv.string() + "'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("error: "), std::string::npos);
  EXPECT_NE(r.err.find("no labels"), std::string::npos) << r.err;
  test::write_file(db / "bad_labels.txt", "head\r\n1 2 99999\r\n");
  r = run_graft("descriptor '" + (db / "m0.off").string() + "' --labels '" + (db / "bad_labels.txt").string() +
                "' --out '" + csv.string() + "'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("face 99999"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(csv));
}

}  // namespace
}  // namespace graft
