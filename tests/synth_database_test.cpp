// The generated database: files, determinism, `graft generate` through the real executable,
// and the default database the build generates.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdlib>
#include <map>
#include <set>

#include "core/mesh/io.hpp"
#include "core/mesh/topology.hpp"
#include "core/synth/canonical.hpp"
#include "core/synth/creature.hpp"
#include "core/synth/database.hpp"
#include "core/synth/remesh.hpp"
#include "core/util/error.hpp"
#include "tests/support/test_support.hpp"

namespace graft::synth {
namespace {

std::map<std::string, std::string> read_tree(const fs::path& root) {
  std::map<std::string, std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(root))
    if (e.is_regular_file()) files[fs::relative(e.path(), root).generic_string()] = test::read_file(e.path());
  return files;
}

// Every mesh of a manifest: a closed labeled manifold whose files agree with each other.
void check_database(const fs::path& dir, int count) {
  const auto manifest = nlohmann::json::parse(test::read_file(dir / "manifest.json"));
  std::map<std::string, int> creatures;
  for (const auto& m : manifest["meshes"]) {
    SCOPED_TRACE(m["name"].get<std::string>());
    const std::string family = m["family"];
    ++creatures[family + m["creature"].get<std::string>()];
    LoadOptions load;
    load.require_labels = true;
    const Mesh mesh = load_mesh(dir / m["files"]["mesh"].get<std::string>(), load);
    EXPECT_TRUE(mesh.warnings.empty());
    EXPECT_EQ(mesh.num_vertices(), m["vertices"].get<int>());
    EXPECT_EQ(connected_components(mesh).count, 1);
    EXPECT_TRUE(boundary_loops(mesh).empty());
    const Labels labels = mesh.labels();
    std::set<std::string> names(labels.names.begin(), labels.names.end());
    const auto& expected = family_labels(family);
    EXPECT_EQ(names, std::set<std::string>(expected.begin(), expected.end()));
    std::vector<int> per_label(labels.names.size(), 0);
    for (int l : labels.face) {
      ASSERT_NE(l, Labels::kNone);
      ++per_label[l];
    }
    for (int n : per_label) EXPECT_GT(n, 0);
    const CanonicalCoords canon = read_canonical_csv(dir / m["files"]["canonical"].get<std::string>());
    EXPECT_EQ(static_cast<int>(canon.vertex.size()), mesh.num_vertices());
    for (const auto& other : m["same_creature_as"]) EXPECT_TRUE(fs::exists(dir / other.get<std::string>()));
  }
  EXPECT_EQ(static_cast<int>(creatures.size()), 2 * count);
}

// Every mesh of a generated database is what geodesics and transfer need: closed, 2-manifold,
// one component of genus 0, no degenerate faces and no faces crossing each other (CGAL).
int check_every_surface(const fs::path& dir) {
  const auto manifest = nlohmann::json::parse(test::read_file(dir / "manifest.json"));
  int checked = 0;
  for (const auto& m : manifest["meshes"]) {
    SCOPED_TRACE(dir.string() + ": " + m["name"].get<std::string>());
    const Surface s = load_mesh(dir / m["files"]["mesh"].get<std::string>()).to_surface();
    const SurfaceCheck k = check_surface(s);
    EXPECT_TRUE(k.closed_manifold()) << k.boundary_edges << " " << k.nonmanifold_edges << " " << k.nonmanifold_vertices;
    EXPECT_EQ(k.components, 1);
    EXPECT_EQ(k.euler, 2);
    EXPECT_EQ(k.degenerate_faces, 0);
    EXPECT_EQ(count_self_intersections(s), 0);
    ++checked;
  }
  return checked;
}

TEST(SynthDatabase, WritesCleanFilesAndIsByteIdenticalForOneSeed) {
  const auto a = test::temp_dir("synth_db_a"), b = test::temp_dir("synth_db_b");
  DatabaseOptions options;
  options.seed = 9;
  options.count = 2;
  const auto manifest = generate_database(a, options);
  EXPECT_EQ(manifest["meshes"].size(), 6u);  // creature 0 of each family also at high resolution
  check_database(a, 2);
  generate_database(b, options);
  const auto ta = read_tree(a), tb = read_tree(b);
  ASSERT_EQ(ta.size(), 1 + 6 * 3u);
  EXPECT_TRUE(ta == tb);

  // Another seed, index or family gives another creature.
  const auto pose = [](const CreatureParams& p) { return p.pose; };
  EXPECT_NE(pose(creature_params(9, "biped", 1)), pose(creature_params(10, "biped", 1)));
  EXPECT_NE(pose(creature_params(9, "biped", 1)), pose(creature_params(9, "biped", 2)));
  EXPECT_EQ(pose(creature_params(9, "biped", 1)), pose(creature_params(9, "biped", 1)));
}

TEST(SynthDatabase, ASmallerRunRemovesStaleFilesAndKeepsCreatures) {
  const auto dir = test::temp_dir("synth_db_stale");
  DatabaseOptions options;
  options.count = 2;
  generate_database(dir, options);
  const std::string first = test::read_file(dir / "quadruped/quadruped_00_lo.off");
  options.count = 1;
  generate_database(dir, options);
  EXPECT_FALSE(fs::exists(dir / "biped/biped_01_lo.off"));
  EXPECT_FALSE(fs::exists(dir / "biped/biped_01_lo_canonical.csv"));
  // Creature 0 does not depend on the count.
  EXPECT_EQ(test::read_file(dir / "quadruped/quadruped_00_lo.off"), first);
  check_database(dir, 1);
}

TEST(SynthDatabase, RejectsBadCountsAndFolders) {
  DatabaseOptions options;
  options.count = 0;
  EXPECT_THROW(generate_database(test::temp_dir("synth_db_bad"), options), InputError);
  const auto file = test::temp_dir("synth_db_file") / "plain.txt";
  test::write_file(file, "x");
  options.count = 1;
  EXPECT_THROW(generate_database(file / "db", options), InputError);
}

TEST(CliGenerate, WritesTheDatabase) {
  const auto dir = test::temp_dir("cli_generate") / "db";
  const auto r = test::run_graft("generate --out '" + dir.string() + "' --seed 3 --count 4");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("biped_00_lo"), std::string::npos) << r.err;  // progress on stderr
  EXPECT_NE(r.out.find("generated 12 meshes"), std::string::npos) << r.out;
  const auto manifest = nlohmann::json::parse(test::read_file(dir / "manifest.json"));
  EXPECT_EQ(manifest["seed"], 3);
  EXPECT_EQ(manifest["count"], 4);
  int pairs = 0;
  for (const auto& m : manifest["meshes"]) pairs += !m["same_creature_as"].empty();
  EXPECT_EQ(pairs, 8);  // creatures 0 and 3 of each family, at two resolutions
  for (const char* f : {"biped/biped_03_hi.off", "biped/biped_03_hi_labels.txt", "biped/biped_03_hi_canonical.csv",
                        "quadruped/quadruped_02_lo.off", "quadruped/quadruped_02_lo_labels.txt",
                        "quadruped/quadruped_02_lo_canonical.csv"})
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  check_database(dir, 4);
}

TEST(CliGenerate, BadUsageFailsWithAnError) {
  const auto dir = test::temp_dir("cli_generate_bad");
  auto r = test::run_graft("generate --out '" + (dir / "db").string() + "' --count 0");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("error:"), std::string::npos) << r.err;
  test::write_file(dir / "file", "x");
  r = test::run_graft("generate --out '" + (dir / "file" / "db").string() + "'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("error:"), std::string::npos) << r.err;
  r = test::run_graft("generate --count 2");  // --out is required
  EXPECT_EQ(r.exit_code, 2);
  r = test::run_graft("generate --out '" + (dir / "db").string() + "' --count many");
  EXPECT_EQ(r.exit_code, 2);
  r = test::run_graft("generate --help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("rest_x"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("same_creature_as"), std::string::npos) << r.out;
}

TEST(SynthDefaultDatabase, HasAtLeastTwelveCreaturesWithTwinResolutions) {
  const fs::path dir = GRAFT_DEFAULT_DB;
  ASSERT_TRUE(fs::exists(dir / "manifest.json")) << "the build generates " << dir;
  const auto manifest = nlohmann::json::parse(test::read_file(dir / "manifest.json"));
  std::set<std::string> creatures;
  int twins = 0;
  for (const auto& m : manifest["meshes"]) {
    creatures.insert(m["creature"].get<std::string>());
    twins += !m["same_creature_as"].empty();
  }
  EXPECT_GE(creatures.size(), 12u);
  EXPECT_GE(twins, 4);
}

TEST(SynthDefaultDatabase, EveryMeshIsCleanAndFreeOfSelfIntersections) {
  const fs::path dir = GRAFT_DEFAULT_DB;
  ASSERT_TRUE(fs::exists(dir / "manifest.json")) << "the build generates " << dir;
  EXPECT_EQ(check_every_surface(dir), 16);  // 12 creatures, 4 of them also at high resolution
}

// Other seeds: creature 0 of each family at both resolutions (the high-resolution meshes are
// where remeshing can fold thin tips: core/synth/creature.cpp). Fewer seeds under the
// sanitizers, which make meshing slow.
TEST(SynthDatabase, OtherSeedsGiveCleanMeshesAtBothResolutions) {
  const int last = std::getenv("GRAFT_SANITIZED") ? 2 : 5;
  for (int seed = 2; seed <= last; ++seed) {
    const auto dir = test::temp_dir("synth_db_seed_" + std::to_string(seed));
    DatabaseOptions options;
    options.seed = static_cast<std::uint64_t>(seed);
    options.count = 1;
    generate_database(dir, options);
    EXPECT_EQ(check_every_surface(dir), 4);
  }
}

}  // namespace
}  // namespace graft::synth
