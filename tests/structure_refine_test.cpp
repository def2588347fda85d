// Label borders moved to creases (core/structure/refine.hpp).
#include <gtest/gtest.h>

#include "core/structure/refine.hpp"

namespace graft {
namespace {

// A valley folded along x = 0 (z = |x| over [-1, 1]^2, normals up, so the fold is concave),
// 40 x 40 squares of two triangles each; faces with centroid x < `border` are labeled "left".
struct Valley {
  Mesh mesh;
  std::vector<double> centroid_x;
};
Valley valley(double border) {
  const int n = 40;
  Surface s;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      const double x = -1.0 + 2.0 * i / n, y = -1.0 + 2.0 * j / n;
      s.vertices.emplace_back(x, y, std::abs(x));
    }
  auto at = [&](int i, int j) { return j * (n + 1) + i; };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      s.faces.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      s.faces.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  Valley v{Mesh::from_surface(s, "valley"), {}};
  Labels l;
  l.names = {"left", "right"};
  for (const Tri& t : s.faces) {
    const double x = (s.vertices[t[0]].x() + s.vertices[t[1]].x() + s.vertices[t[2]].x()) / 3.0;
    v.centroid_x.push_back(x);
    l.face.push_back(x < border ? 0 : 1);
  }
  v.mesh.set_labels(l);
  return v;
}

// A border 0.1 beside the fold (0.14 along the surface; sqrt(area) is 2.38, so the default reach
// of 0.1 of it is 0.24) moves onto the fold; one 0.5 away (0.71) stays where it is; with reach 0
// nothing moves.
TEST(StructureRefine, ABorderNearACreaseMovesOntoItAndAFarOneStays) {
  const Valley near = valley(0.1);
  const Labels moved = structure::refine_borders(near.mesh, near.mesh.labels());
  ASSERT_EQ(moved.face.size(), near.centroid_x.size());
  EXPECT_EQ(moved.names, near.mesh.labels().names);
  int wrong = 0;
  for (std::size_t f = 0; f < moved.face.size(); ++f) wrong += moved.face[f] != (near.centroid_x[f] < 0 ? 0 : 1);
  EXPECT_EQ(wrong, 0);

  const Valley far = valley(0.5);
  EXPECT_EQ(structure::refine_borders(far.mesh, far.mesh.labels()).face, far.mesh.labels().face);
  structure::RefineOptions off;
  off.reach = 0;
  EXPECT_EQ(structure::refine_borders(near.mesh, near.mesh.labels(), off).face, near.mesh.labels().face);
}

// One label, or a labeling that does not fit the mesh, comes back unchanged.
TEST(StructureRefine, NothingToMoveComesBackAsItWas) {
  const Valley v = valley(0.1);
  Labels one;
  one.names = {"all"};
  one.face.assign(v.centroid_x.size(), 0);
  EXPECT_EQ(structure::refine_borders(v.mesh, one).face, one.face);
  Labels short_labels = v.mesh.labels();
  short_labels.face.pop_back();
  EXPECT_EQ(structure::refine_borders(v.mesh, short_labels).face, short_labels.face);
}

}  // namespace
}  // namespace graft
