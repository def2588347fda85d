// Reeb graphs cached on disk: a stored graph comes back equal; a corrupt, outdated, foreign or
// unreadable entry is detected, recomputed and written again; a changed mesh or option is never
// served the old graph; a folder that cannot be written still gives the graph.
#include <gtest/gtest.h>

#include <fstream>

#include "core/structure/cache.hpp"
#include "core/util/byte_record.hpp"
#include "tests/support/structure_fixtures.hpp"
#include "tests/support/test_support.hpp"

namespace graft {
namespace {

namespace fs = std::filesystem;
using structure::GraphCacheUse;
using structure::GraphDiskCache;

Mesh star_mesh() { return Mesh::from_surface(test::plus_star(1.0, 0.25, 0.09)); }

void expect_same_graph(const structure::ReebGraph& a, const structure::ReebGraph& b) {
  ASSERT_EQ(a.nodes.size(), b.nodes.size());
  for (std::size_t k = 0; k < a.nodes.size(); ++k) {
    EXPECT_EQ(a.nodes[k].faces, b.nodes[k].faces);
    EXPECT_EQ(a.nodes[k].descriptor, b.nodes[k].descriptor);
    EXPECT_EQ(a.nodes[k].f_mean, b.nodes[k].f_mean);
    EXPECT_EQ(a.nodes[k].area, b.nodes[k].area);
    EXPECT_EQ(a.nodes[k].subgraph_area, b.nodes[k].subgraph_area);
  }
  ASSERT_EQ(a.arcs.size(), b.arcs.size());
  for (std::size_t k = 0; k < a.arcs.size(); ++k) {
    EXPECT_EQ(a.arcs[k].from, b.arcs[k].from);
    EXPECT_EQ(a.arcs[k].to, b.arcs[k].to);
    EXPECT_EQ(a.arcs[k].contour, b.arcs[k].contour);
  }
  EXPECT_EQ(a.face_node, b.face_node);
  EXPECT_EQ(a.vertex_f, b.vertex_f);
  EXPECT_EQ(a.plateau, b.plateau);
}

std::string slurp(const fs::path& p) { return test::read_file(p); }
void spit(const fs::path& p, const std::string& s) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << s;
}

// Rewrites a record's checksum after an edit (so that the edit, not the checksum, is what fails).
std::string with_checksum(std::string record) {
  record.resize(record.size() - 8);
  Fnv1a f;
  f.bytes(record.data(), record.size());
  put_value(record, f.h);
  return record;
}

class StructureCache : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = test::temp_dir("structure_cache");
    mesh_ = star_mesh();
    key_ = structure::graph_key(mesh_, options_);
  }
  // Through the cache: whether it was a hit, and the graph.
  structure::ReebGraph through(bool* hit) const {
    return structure::cached_reeb_graph(mesh_, options_, GraphCacheUse{true, dir_}, hit);
  }
  fs::path dir_;
  Mesh mesh_;
  structure::ReebOptions options_;
  std::uint64_t key_ = 0;
};

TEST_F(StructureCache, AStoredGraphComesBackEqual) {
  bool hit = true;
  const auto built = through(&hit);
  EXPECT_FALSE(hit);
  const fs::path file = GraphDiskCache(dir_).file_for(key_);
  ASSERT_TRUE(fs::exists(file));
  EXPECT_EQ(file.extension(), ".greeb");
  const auto again = through(&hit);
  EXPECT_TRUE(hit);
  expect_same_graph(built, again);
  // No temporary is left beside the entry (the write is a rename of a finished file).
  int files = 0;
  for (const auto& e : fs::directory_iterator(dir_)) files += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(files, 1);
  // Off: neither read nor written.
  fs::remove(file);
  structure::cached_reeb_graph(mesh_, options_, GraphCacheUse{false, dir_}, &hit);
  EXPECT_FALSE(hit);
  EXPECT_FALSE(fs::exists(file));
}

TEST_F(StructureCache, ACorruptEntryIsRecomputedAndRewritten) {
  bool hit = false;
  const auto built = through(&hit);
  const fs::path file = GraphDiskCache(dir_).file_for(key_);
  const std::string good = slurp(file);
  // One flipped byte in the middle, a truncated record, an empty file, another file's bytes.
  std::string flipped = good;
  flipped[flipped.size() / 2] ^= 0x5a;
  for (const std::string& bad :
       {flipped, good.substr(0, good.size() / 3), std::string(), std::string("GRFTREB\nxxxxxxxxxx")}) {
    spit(file, bad);
    EXPECT_FALSE(GraphDiskCache(dir_).load(key_, mesh_).has_value());
    const auto again = through(&hit);
    EXPECT_FALSE(hit);
    expect_same_graph(built, again);
    // Written again (the same graph; the bytes differ in the stored timings).
    const auto stored = GraphDiskCache(dir_).load(key_, mesh_);
    ASSERT_TRUE(stored.has_value());
    expect_same_graph(built, *stored);
  }
  // A folder where the entry should be: a miss, the graph still built.
  fs::remove(file);
  fs::create_directories(file);
  const auto from_folder = through(&hit);
  EXPECT_FALSE(hit);
  expect_same_graph(built, from_folder);
}

// Checksummed but wrong: another version, another key, another mesh's size, or values no
// graph of this mesh can have (a crafted file must not reach the matching's indexing).
TEST_F(StructureCache, AStaleOrInvalidEntryIsRefusedEvenWithAGoodChecksum) {
  bool hit = false;
  through(&hit);
  const fs::path file = GraphDiskCache(dir_).file_for(key_);
  const std::string good = slurp(file);
  const std::size_t version_at = 8, key_at = 12, faces_at = 24;
  auto edited = [&](std::size_t at, std::uint32_t value) {
    std::string s = good;
    std::memcpy(&s[at], &value, sizeof value);
    return with_checksum(s);
  };
  std::string vertex_f_out_of_range = good;
  // The last vertex value (before the checksum) set to 2: outside the normalized 0..1.
  const double two = 2.0;
  std::memcpy(&vertex_f_out_of_range[good.size() - 16], &two, sizeof two);
  for (const std::string& bad :
       {edited(version_at, structure::kGraphCacheVersion + 1), edited(key_at, 12345),
        edited(faces_at, static_cast<std::uint32_t>(mesh_.num_faces() + 1)), with_checksum(vertex_f_out_of_range)}) {
    spit(file, bad);
    EXPECT_FALSE(GraphDiskCache(dir_).load(key_, mesh_).has_value());
    through(&hit);
    EXPECT_FALSE(hit);
    EXPECT_TRUE(GraphDiskCache(dir_).load(key_, mesh_).has_value()) << "written again";
  }
}

// The key follows the content and the options, never the file: a moved vertex or another band
// count is a different entry, not the old graph.
TEST_F(StructureCache, AChangedMeshOrOptionIsAnotherEntry) {
  bool hit = false;
  through(&hit);
  Surface s = test::plus_star(1.0, 0.25, 0.09);
  s.vertices[0] += Vec3(0.01, 0, 0);
  const Mesh moved = Mesh::from_surface(s);
  EXPECT_NE(structure::graph_key(moved, options_), key_);
  structure::cached_reeb_graph(moved, options_, GraphCacheUse{true, dir_}, &hit);
  EXPECT_FALSE(hit);
  structure::ReebOptions other = options_;
  other.bands = options_.bands + 1;
  EXPECT_NE(structure::graph_key(mesh_, other), key_);
  const auto g = structure::cached_reeb_graph(mesh_, other, GraphCacheUse{true, dir_}, &hit);
  EXPECT_FALSE(hit);
  EXPECT_EQ(g.vertex_f.size(), static_cast<std::size_t>(mesh_.num_vertices()));
}

// A cache folder that cannot be made (its parent is a file; as root a read-only folder would still
// be written): the graph still comes, the failure only logged.
TEST_F(StructureCache, AnUnwritableFolderStillGivesTheGraph) {
  test::write_file(dir_ / "file", "not a folder");
  const fs::path bad = dir_ / "file" / "cache";
  bool hit = true;
  const auto g = structure::cached_reeb_graph(mesh_, options_, GraphCacheUse{true, bad}, &hit);
  EXPECT_FALSE(hit);
  EXPECT_FALSE(g.nodes.empty());
  EXPECT_EQ(test::read_file(dir_ / "file"), "not a folder");
}

}  // namespace
}  // namespace graft
