#include "core/mesh/io.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "core/mesh/topology.hpp"
#include "core/util/error.hpp"
#include "tests/support/test_support.hpp"

namespace graft {
namespace {

using test::temp_dir;
using test::write_file;

const char* kTetra = "OFF\n4 4 6\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";

// Expects load to throw an InputError whose message contains every fragment.
void expect_error(const fs::path& path, std::initializer_list<std::string> fragments, LoadOptions opt = {}) {
  try {
    load_mesh(path, opt);
    ADD_FAILURE() << "no error for " << path;
  } catch (const InputError& e) {
    for (const auto& f : fragments) {
      EXPECT_NE(std::string(e.what()).find(f), std::string::npos) << "'" << f << "' not in: " << e.what();
    }
  }
}

TEST(MeshIo, ReadsOffWithEdgeCountAndComments) {
  const auto dir = temp_dir("off");
  write_file(dir / "t.off", std::string("# a comment\n") + kTetra);
  const Mesh m = load_mesh(dir / "t.off");
  EXPECT_EQ(m.num_vertices(), 4);
  EXPECT_EQ(m.num_faces(), 4);
  EXPECT_TRUE(m.warnings.empty());
  EXPECT_TRUE(boundary_loops(m).empty());
}

TEST(MeshIo, RoundTripsEveryFormatWithLabels) {
  const auto dir = temp_dir("roundtrip");
  Mesh m = Mesh::from_surface(test::icosphere(2), "sphere");
  Labels l;
  l.names = {"top", "bottom"};
  for (int f = 0; f < m.num_faces(); ++f) l.face.push_back(f % 2);
  m.set_labels(l);
  for (const char* ext : {".off", ".obj", ".ply", ".stl"}) {
    const fs::path p = dir / (std::string("s") + ext);
    save_mesh(m, p);
    if (std::string(ext) != ".ply") save_psb_labels(m.labels(), psb_labels_path(p));
    const Mesh r = load_mesh(p);
    ASSERT_EQ(r.num_vertices(), m.num_vertices()) << ext;
    ASSERT_EQ(r.num_faces(), m.num_faces()) << ext;
    ASSERT_TRUE(r.has_labels()) << ext;
    EXPECT_EQ(r.label_names(), m.label_names()) << ext;
    for (int f = 0; f < m.num_faces(); ++f) ASSERT_EQ(r.face_label(f), m.face_label(f)) << ext << " face " << f;
    // STL has no shared vertices, so its vertex order is that of first appearance: compare the
    // corners of each face.
    double err = 0;
    const Surface a = m.to_surface(), b = r.to_surface();
    for (int f = 0; f < a.num_faces(); ++f) {
      for (int k = 0; k < 3; ++k) err = std::max(err, (a.vertices[a.faces[f][k]] - b.vertices[b.faces[f][k]]).norm());
    }
    EXPECT_LT(err, 1e-6) << ext;
  }
}

TEST(MeshIo, ReadsPsbLabelsWithCrlfAndCaseInsensitiveNames) {
  const auto dir = temp_dir("psb_labels");
  write_file(dir / "t.off", kTetra);
  write_file(dir / "t_labels.txt", "lowerArm\r\n1 2\r\nhead\r\n3 4\r\n");
  const Mesh m = load_mesh(dir / "t.off");
  ASSERT_TRUE(m.has_labels());
  EXPECT_EQ(m.labels().find("LOWERARM"), 0);
  EXPECT_EQ(m.face_label(0), 0);
  EXPECT_EQ(m.face_label(3), 1);
  EXPECT_EQ(m.label_vertices(1), (std::vector<int>{0, 1, 2, 3}));
}

TEST(MeshIo, ReadsSegLabelsWithNames) {
  const auto dir = temp_dir("seg");
  write_file(dir / "t.off", kTetra);
  write_file(dir / "t.seg", "0\n0\n1\n1\n");
  write_file(dir / "t.seg.names", "body\nfin\n");
  const Mesh m = load_mesh(dir / "t.off");
  EXPECT_EQ(m.label_names(), (std::vector<std::string>{"body", "fin"}));
  EXPECT_EQ(m.face_label(2), 1);
}

TEST(MeshIo, PlyVertexLabelsBecomeFaceLabels) {
  const auto dir = temp_dir("ply_vlabels");
  write_file(dir / "t.ply",
             "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
             "property int label\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n"
             "0 0 0 0\n1 0 0 0\n0 1 0 1\n0 0 1 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  const Mesh m = load_mesh(dir / "t.ply");
  ASSERT_TRUE(m.has_labels());
  EXPECT_EQ(m.face_label(1), 0);  // vertices 0 1 3: labels 0 0 1
  EXPECT_EQ(m.face_label(3), 1);  // vertices 1 2 3: labels 0 1 1
  EXPECT_EQ(m.label_names(), (std::vector<std::string>{"label0", "label1"}));
}

TEST(MeshIo, BadInputsNameWhatIsWrong) {
  const auto dir = temp_dir("bad");
  expect_error(dir / "missing.off", {"missing.off", "no such file"});
  write_file(dir / "empty.off", "");
  expect_error(dir / "empty.off", {"empty"});
  write_file(dir / "trunc.off", "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n");
  expect_error(dir / "trunc.off", {"trunc.off", "truncated", "face 2"});
  write_file(dir / "truncv.off", "OFF\n4 4 0\n0 0 0\n1 0\n");
  expect_error(dir / "truncv.off", {"truncated", "vertex"});
  write_file(dir / "nan.off", "OFF\n4 4 0\n0 0 0\n1 nan 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n");
  expect_error(dir / "nan.off", {"nan.off:4", "not finite"});
  write_file(dir / "inf.obj", "v 0 0 0\nv 1 0 inf\nv 0 1 0\nf 1 2 3\n");
  expect_error(dir / "inf.obj", {"inf.obj:2", "not finite"});
  write_file(dir / "range.off", "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 9\n3 1 2 3\n");
  expect_error(dir / "range.off", {"range.off:9", "face 2", "vertex 9", "4 vertices"});
  write_file(dir / "notoff.off", "PLY\n");
  expect_error(dir / "notoff.off", {"not an OFF file"});
  write_file(dir / "x.xyz", "1 2 3");
  expect_error(dir / "x.xyz", {"unknown mesh format"});
  write_file(dir / "trunc.stl", std::string(80, ' ') + std::string("\x05\0\0\0", 4) + std::string(60, '\0'));
  expect_error(dir / "trunc.stl", {"truncated binary STL", "5 facets"});
  write_file(dir / "trunc.ply", "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\n");
  expect_error(dir / "trunc.ply", {"end_header"});
  // Three faces on one edge: non-manifold.
  write_file(dir / "nm.off", "OFF\n5 3 0\n0 0 0\n1 0 0\n0 1 0\n0 -1 0\n0 0 1\n3 0 1 2\n3 1 0 3\n3 0 1 4\n");
  expect_error(dir / "nm.off", {"nm.off", "face 2", "non-manifold"});
}

TEST(MeshIo, LabelFilesMustCoverEveryFaceExactlyOnce) {
  const auto dir = temp_dir("bad_labels");
  write_file(dir / "t.off", kTetra);
  write_file(dir / "t_labels.txt", "a\r\n1 2\r\nb\r\n3\r\n");
  expect_error(dir / "t.off", {"t_labels.txt", "1 of 4 faces have no label", "faces 4"});
  write_file(dir / "t_labels.txt", "a\r\n1 2\r\nb\r\n2 3 4\r\n");
  expect_error(dir / "t.off", {"t_labels.txt:4", "face 2 is labeled twice", "'a' on line 2"});
  write_file(dir / "t.off", kTetra);
  write_file(dir / "t_labels.txt", "a\r\n1 2\r\nb\r\n3 4 7\r\n");
  expect_error(dir / "t.off", {"t_labels.txt:4", "face 7", "faces 1..4"});
  write_file(dir / "t_labels.txt", "a\r\n1 2 3 4\r\nb\r\n");
  expect_error(dir / "t.off", {"truncated", "'b'"});
  write_file(dir / "t_labels.txt", "a\r\n1 2 3 4\r\n");
  write_file(dir / "other.seg", "0\n1\n");
  LoadOptions opt;
  opt.labels = dir / "other.seg";
  expect_error(dir / "t.off", {"other.seg", "2 labels for a mesh of 4 faces"}, opt);
  LoadOptions need;
  need.load_labels = false;
  need.require_labels = true;
  expect_error(dir / "t.off", {"no labels"}, need);
}

TEST(MeshIo, RepairsWhatLaterStepsNeedAndWarns) {
  const auto dir = temp_dir("repair");
  // An open square (a hole), a second component, an isolated vertex, a quad and a face with a
  // repeated vertex.
  write_file(dir / "r.off",
             "OFF\n9 4 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n5 5 5\n3 0 0\n4 0 0\n3 1 0\n9 9 9\n"
             "4 0 1 2 3\n3 5 6 7\n3 5 5 6\n3 1 1 1\n");
  const Mesh m = load_mesh(dir / "r.off");
  EXPECT_EQ(m.num_vertices(), 7);  // vertices 4 and 8 were isolated
  EXPECT_EQ(m.num_faces(), 3);
  std::string all;
  for (const auto& w : m.warnings) all += w + "\n";
  EXPECT_NE(all.find("1 polygons with more than 3 sides were triangulated"), std::string::npos) << all;
  EXPECT_NE(all.find("2 faces that repeat a vertex were removed"), std::string::npos) << all;
  EXPECT_NE(all.find("2 isolated vertices were removed"), std::string::npos) << all;
  EXPECT_NE(all.find("2 boundary loops"), std::string::npos) << all;
  EXPECT_NE(all.find("2 connected components"), std::string::npos) << all;
}

TEST(MeshIo, SelectionFilesAreChecked) {
  const auto dir = temp_dir("sel");
  write_file(dir / "s.txt", "3\n1\n\n3\n");
  EXPECT_EQ(read_selection(dir / "s.txt", 4), (std::vector<int>{1, 3}));
  write_file(dir / "s.txt", "1\n4\n");
  try {
    read_selection(dir / "s.txt", 4);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("s.txt:2: vertex index 4 is out of range"), std::string::npos) << e.what();
  }
  write_file(dir / "s.txt", "1\nabc\n");
  EXPECT_THROW(read_selection(dir / "s.txt", 4), InputError);
}

TEST(MeshIo, EveryPsbMeshLoadsWithItsLabels) {
  const fs::path psb = test::psb_dir();
  if (psb.empty()) GTEST_SKIP() << "../shared/data/psb is absent; skipping the PSB load test";
  int count = 0;
  for (const auto& entry : fs::recursive_directory_iterator(psb)) {
    if (!is_mesh_file(entry.path())) continue;
    LoadOptions opt;
    opt.require_labels = true;
    const Mesh m = load_mesh(entry.path(), opt);
    EXPECT_GT(m.num_faces(), 0);
    EXPECT_GE(m.label_names().size(), 2u) << entry.path();
    for (int f = 0; f < m.num_faces(); ++f) ASSERT_GE(m.face_label(f), 0) << entry.path();
    EXPECT_TRUE(boundary_loops(m).empty()) << entry.path();
    ++count;
  }
  EXPECT_EQ(count, 100);
}

}  // namespace
}  // namespace graft
