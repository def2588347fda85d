// core/mesh/adjacency: known answers on small triangle lists, manifold or not.
#include <gtest/gtest.h>

#include "core/mesh/adjacency.hpp"

namespace graft {
namespace {

std::vector<int> row(const Csr& c, int r) { return {c[r].begin(), c[r].end()}; }

// Two triangles sharing edge (1, 2), a third hanging on the same edge (non-manifold), and a
// separate triangle; vertex 7 is on no face.
const std::vector<Tri> kFaces = {{0, 1, 2}, {2, 1, 3}, {1, 2, 4}, {5, 6, 8}};
constexpr int kVertices = 9;

TEST(MeshAdjacency, VertexFacesListEachVertexsFacesAscending) {
  const Csr c = vertex_faces(kFaces, kVertices);
  ASSERT_EQ(c.rows(), kVertices);
  EXPECT_EQ(row(c, 0), (std::vector<int>{0}));
  EXPECT_EQ(row(c, 1), (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(row(c, 2), (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(row(c, 7), (std::vector<int>{}));
  EXPECT_EQ(row(c, 8), (std::vector<int>{3}));
}

TEST(MeshAdjacency, NeighboursComeOnceInWalkingOrder) {
  const Csr c = vertex_neighbours(kFaces, kVertices);
  // Vertex 1: face 0 gives 2 then 0, face 1 gives 3 (2 again is dropped), face 2 gives 4.
  EXPECT_EQ(row(c, 1), (std::vector<int>{2, 0, 3, 4}));
  EXPECT_EQ(row(c, 2), (std::vector<int>{0, 1, 3, 4}));
  EXPECT_EQ(row(c, 7).size(), 0u);
  EXPECT_EQ(row(c, 5), (std::vector<int>{6, 8}));
}

TEST(MeshAdjacency, EdgesAscendingWithTheirCorners) {
  const EdgeCorners e = edge_corners(kFaces, kVertices);
  // Undirected edges: 01 02 12 13 14 23 24 56 58 68.
  ASSERT_EQ(e.ends.size(), 10u);
  EXPECT_EQ(e.ends[0], (std::array<int, 2>{0, 1}));
  EXPECT_EQ(e.ends[2], (std::array<int, 2>{1, 2}));
  EXPECT_EQ(e.ends[9], (std::array<int, 2>{6, 8}));
  // Edge (1, 2): face 0's edge 1 (1 -> 2), face 1's edge 0 (2 -> 1), face 2's edge 0 (1 -> 2).
  EXPECT_EQ(row(e.corners, 2), (std::vector<int>{1, 3, 6}));
  EXPECT_EQ(row(e.corners, 0), (std::vector<int>{0}));  // boundary edge (0, 1): face 0's edge 0
}

TEST(MeshAdjacency, FacesWithARepeatedVertexHaveNoEdges) {
  const EdgeCorners e = edge_corners({{0, 0, 1}, {0, 1, 2}}, 3);
  ASSERT_EQ(e.ends.size(), 3u);
  for (const auto& c : e.corners.items) EXPECT_GE(c, 3);  // all from face 1
}

TEST(MeshAdjacency, ComponentsNumberedBySmallestVertex) {
  const VertexComponents c = vertex_components(kFaces, kVertices);
  EXPECT_EQ(c.count, 2);
  EXPECT_EQ(c.id, (std::vector<int>{0, 0, 0, 0, 0, 1, 1, -1, 1}));
  // Only the separate triangle used.
  const std::vector<char> use = {0, 0, 0, 1};
  const VertexComponents d = vertex_components(kFaces, kVertices, &use);
  EXPECT_EQ(d.count, 1);
  EXPECT_EQ(d.id, (std::vector<int>{-1, -1, -1, -1, -1, 0, 0, -1, 0}));
}

TEST(MeshAdjacency, DisjointSetsJoinTransitively) {
  DisjointSets s(5);
  s.unite(0, 1);
  s.unite(3, 4);
  s.unite(1, 4);
  EXPECT_EQ(s.find(0), s.find(3));
  EXPECT_NE(s.find(0), s.find(2));
  EXPECT_EQ(s.find(4), s.find(4));
}

}  // namespace
}  // namespace graft
