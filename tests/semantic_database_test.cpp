#include "core/semantic/database.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "core/mesh/io.hpp"
#include "core/util/error.hpp"
#include "tests/support/test_support.hpp"

namespace graft::semantic {
namespace {

Mesh labeled_sphere(int sub, const std::vector<std::string>& names, double shift = 0) {
  Surface s = test::icosphere(sub);
  for (auto& p : s.vertices) p.x() += shift;
  Mesh m = Mesh::from_surface(s, "sphere");
  Labels l;
  l.names = names;
  for (const Tri& t : s.faces) l.face.push_back(s.vertices[t[0]].z() > 0 ? 0 : static_cast<int>(names.size()) - 1);
  m.set_labels(l);
  return m;
}

DatabaseOptions quick(const fs::path& cache) {
  DatabaseOptions o;
  o.method = geodesic::Method::Heat;
  o.cache_dir = cache;
  return o;
}

TEST(SemanticCache, RoundTripsAndRejectsCorruptOrStaleFiles) {
  const auto dir = test::temp_dir("cache");
  const Mesh m = labeled_sphere(2, {"top", "bottom"});
  const Descriptor d = compute_descriptor(m, {geodesic::Method::Heat});
  const DescriptorCache cache(dir);
  const auto key = descriptor_key(m, geodesic::Method::Heat);
  EXPECT_FALSE(cache.load(key, m.num_vertices()));
  cache.store(key, d);
  auto back = cache.load(key, m.num_vertices());
  ASSERT_TRUE(back);
  EXPECT_EQ(back->labels, d.labels);
  EXPECT_EQ(back->distance, d.distance);
  // Another method, another content or other labels: another key.
  EXPECT_NE(descriptor_key(m, geodesic::Method::Exact), key);
  EXPECT_NE(descriptor_key(labeled_sphere(2, {"top", "bottom"}, 0.1), geodesic::Method::Heat), key);
  EXPECT_NE(descriptor_key(labeled_sphere(2, {"top", "Bottom"}), geodesic::Method::Heat), key);
  // A flipped byte in the payload: rejected.
  {
    std::fstream f(cache.file_for(key), std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(200);
    f.put('\x7f');
  }
  EXPECT_FALSE(cache.load(key, m.num_vertices()));
  // A truncated file: rejected.
  cache.store(key, d);
  fs::resize_file(cache.file_for(key), 100);
  EXPECT_FALSE(cache.load(key, m.num_vertices()));
}

TEST(SemanticDatabase, ScansRecursivelyMatchesLabelsAndListsUnlabeledAndBroken) {
  const auto dir = test::temp_dir("db");
  const auto cache = test::temp_dir("db_cache");
  Mesh a = labeled_sphere(2, {"Head", "torso"});
  Mesh b = labeled_sphere(2, {"head", "leg"});
  fs::create_directories(dir / "sub");
  save_mesh(a, dir / "a.off");
  save_psb_labels(a.labels(), dir / "a_labels.txt");
  save_mesh(b, dir / "sub" / "b.ply");  // labels inside the PLY
  save_mesh(Mesh::from_surface(test::icosphere(1)), dir / "plain.obj");
  test::write_file(dir / "broken.off", "OFF\n3 1 0\n0 0 0\n");
  const Database db = Database::open(dir, quick(cache));
  ASSERT_EQ(db.entries().size(), 4u);
  EXPECT_EQ(db.num_labeled(), 2);
  EXPECT_EQ(db.label_space(), (std::vector<std::string>{"head", "leg", "torso"}));
  const DatabaseEntry* ea = db.find(dir / "a.off");
  ASSERT_NE(ea, nullptr);
  EXPECT_EQ(ea->label_index, (std::vector<int>{0, 2}));
  const DatabaseEntry* broken = db.find(dir / "broken.off");
  ASSERT_NE(broken, nullptr);
  EXPECT_NE(broken->error.find("truncated"), std::string::npos) << broken->error;
  const DatabaseEntry* plain = db.find(dir / "plain.obj");
  ASSERT_NE(plain, nullptr);
  EXPECT_FALSE(plain->labeled());
  // The cache went to the cache folder, not into the database folder.
  EXPECT_FALSE(fs::exists(dir / ".graft"));
  EXPECT_GE(std::distance(fs::directory_iterator(cache), fs::directory_iterator()), 2);
  // The second open is served from the cache.
  const Database again = Database::open(dir, quick(cache));
  EXPECT_TRUE(again.find(dir / "a.off")->from_cache);
  EXPECT_EQ(again.find(dir / "a.off")->descriptor->distance, ea->descriptor->distance);
}

TEST(SemanticDatabase, ChangedLabelsAreNotServedFromTheCache) {
  const auto dir = test::temp_dir("db_stale");
  const auto cache = test::temp_dir("db_stale_cache");
  Mesh a = labeled_sphere(2, {"head", "torso"});
  save_mesh(a, dir / "a.off");
  save_psb_labels(a.labels(), dir / "a_labels.txt");
  const Database first = Database::open(dir, quick(cache));
  Labels l = a.labels();
  for (int& f : l.face) f = 1 - f;
  save_psb_labels(l, dir / "a_labels.txt");
  const Database second = Database::open(dir, quick(cache));
  EXPECT_FALSE(second.entries()[0].from_cache);
  EXPECT_NE(second.entries()[0].descriptor->distance, first.entries()[0].descriptor->distance);
}

TEST(SemanticDatabase, EmptyFolderIsAnError) {
  const auto dir = test::temp_dir("db_empty");
  EXPECT_THROW(Database::open(dir), InputError);
  EXPECT_THROW(Database::open(dir / "nope"), InputError);
}

}  // namespace
}  // namespace graft::semantic
