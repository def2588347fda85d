#include "core/mesh/topology.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/support/test_support.hpp"

namespace graft {
namespace {

TEST(MeshTopology, VertexAreasSumToSurfaceArea) {
  const Mesh m = Mesh::from_surface(test::icosphere(4), "sphere");
  double sum = 0;
  for (double a : vertex_areas(m)) sum += a;
  EXPECT_NEAR(sum, surface_area(m), 1e-12);
  EXPECT_NEAR(surface_area(m), 4 * M_PI, 0.02 * 4 * M_PI);
}

TEST(MeshTopology, KRingsGrowByEdges) {
  const Mesh m = Mesh::from_surface(test::octahedron(), "octa");
  EXPECT_EQ(k_ring(m, {4}, 1), (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(k_ring(m, {4}, 2), (std::vector<int>{0, 1, 2, 3, 5}));
  EXPECT_TRUE(k_ring(m, {4}, 0).empty());
}

TEST(MeshTopology, ComponentsAndRegions) {
  Surface s = test::octahedron();
  Surface t = test::octahedron();
  for (auto& p : t.vertices) s.vertices.push_back(p + Vec3(5, 0, 0));
  for (auto f : t.faces) s.faces.push_back({f[0] + 6, f[1] + 6, f[2] + 6});
  const Mesh m = Mesh::from_surface(s, "two");
  const Components c = connected_components(m);
  EXPECT_EQ(c.count, 2);
  EXPECT_EQ(c.of_vertex[0], 0);
  EXPECT_EQ(c.of_vertex[7], 1);
  // 0 and 1 are opposite on the octahedron: not adjacent, two regions; 0 and 2 adjacent.
  EXPECT_EQ(connected_regions(m, {0, 1}).size(), 2u);
  EXPECT_EQ(connected_regions(m, {0, 2, 6}).size(), 2u);
}

TEST(MeshTopology, BoundaryLoopsOfAnOpenFan) {
  Surface s;
  s.vertices = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}};
  s.faces = {{0, 1, 2}, {0, 2, 3}};
  const auto loops = boundary_loops(Mesh::from_surface(s));
  ASSERT_EQ(loops.size(), 1u);
  EXPECT_EQ(loops[0].size(), 4u);
}

}  // namespace
}  // namespace graft
