// The extended Reeb graph on shapes whose graph is known, on the topologies the issue names
// (genus one, several components, a plateau), and the sub-part descriptor's invariances.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/structure/reeb_graph.hpp"
#include "core/synth/shapes.hpp"
#include "core/util/error.hpp"
#include "tests/support/structure_fixtures.hpp"
#include "tests/support/test_support.hpp"

namespace graft {
namespace {

using structure::Function;

// What every graph must satisfy: each face in one node, areas summing to 1, arcs running up
// (from a lower node to a higher one, so the graph is acyclic), contours positive.
void expect_valid_graph(const structure::ReebGraph& g, int faces) {
  ASSERT_EQ(static_cast<int>(g.face_node.size()), faces);
  std::vector<int> count(g.nodes.size(), 0);
  for (int n : g.face_node) {
    ASSERT_GE(n, 0);
    ASSERT_LT(n, static_cast<int>(g.nodes.size()));
    ++count[n];
  }
  double area = 0;
  for (std::size_t k = 0; k < g.nodes.size(); ++k) {
    EXPECT_EQ(count[k], static_cast<int>(g.nodes[k].faces.size()));
    EXPECT_GT(g.nodes[k].area, 0);
    EXPECT_LE(g.nodes[k].f_min, g.nodes[k].f_max);
    EXPECT_GE(g.nodes[k].subgraph_area, g.nodes[k].area - 1e-12);
    for (double x : g.nodes[k].descriptor) EXPECT_TRUE(std::isfinite(x));
    area += g.nodes[k].area;
  }
  EXPECT_NEAR(area, 1.0, 1e-9);
  for (const auto& a : g.arcs) {
    EXPECT_LT(a.from, a.to);
    EXPECT_LE(g.nodes[a.from].f_mean, g.nodes[a.to].f_mean);
    EXPECT_GT(a.contour, 0);
  }
}

structure::ReebGraph graph_of(const Surface& s, Function f, bool collapse) {
  structure::ReebOptions o;
  o.function = f;
  o.collapse_chains = collapse;
  return structure::build_reeb_graph(Mesh::from_surface(s), o);
}

std::vector<int> out_degrees(const structure::ReebGraph& g) {
  std::vector<int> d(g.nodes.size(), 0);
  for (const auto& a : g.arcs) ++d[a.from];
  return d;
}

TEST(StructureReeb, CapsuleIsABodyWithTwoEnds) {
  const Surface s = test::capsule();
  for (Function f : {Function::Centroid, Function::Geodesic}) {
    SCOPED_TRACE(structure::to_string(f));
    const auto g = graph_of(s, f, true);
    expect_valid_graph(g, s.num_faces());
    // The middle ring is the minimum; two chains run out to the tips and collapse into one node each.
    ASSERT_EQ(g.nodes.size(), 3u);
    ASSERT_EQ(g.arcs.size(), 2u);
    EXPECT_EQ(out_degrees(g)[0], 2);
    EXPECT_NEAR(g.nodes[1].area, g.nodes[2].area, 0.05);  // symmetric ends
  }
}

TEST(StructureReeb, CapsuleChainsAreSymmetricBeforeCollapsing) {
  const Surface s = test::capsule();
  const auto g = graph_of(s, Function::Centroid, false);
  expect_valid_graph(g, s.num_faces());
  // Bands: one ring in the middle, then two patches per band, one on each side.
  const int n = static_cast<int>(g.nodes.size());
  EXPECT_EQ(n % 2, 1) << n;
  EXPECT_GE(n, 9);
  EXPECT_EQ(out_degrees(g)[0], 2);
  for (int v = 1; v < n; ++v) EXPECT_LE(out_degrees(g)[v], 1);
}

TEST(StructureReeb, PlusStarHasACentreAndFourArms) {
  const Surface s = test::plus_star();
  // Integral geodesic: one minimum in the middle, four arms.
  auto g = graph_of(s, Function::Geodesic, true);
  expect_valid_graph(g, s.num_faces());
  ASSERT_EQ(g.nodes.size(), 5u);
  EXPECT_EQ(out_degrees(g)[0], 4);
  for (int k = 1; k < 5; ++k) EXPECT_NEAR(g.nodes[k].area, g.nodes[1].area, 0.03);
  EXPECT_NEAR(g.nodes[0].subgraph_area, 1.0, 1e-9);  // the centre's sub-part is the whole shape
  // Distance from the centre of a flat star: two minima (the centre's top and bottom, nearest to
  // the centre of mass) meet at a saddle, which branches into the four arms.
  g = graph_of(s, Function::Centroid, true);
  expect_valid_graph(g, s.num_faces());
  ASSERT_EQ(g.nodes.size(), 7u);
  const auto out = out_degrees(g);
  EXPECT_EQ(out[0], 1);
  EXPECT_EQ(out[1], 1);
  EXPECT_EQ(out[2], 4);
  EXPECT_NEAR(g.nodes[0].area, g.nodes[1].area, 0.01);
}

// Where the window draws each node: the plus star's centre node sits at the origin, each arm's
// node out along its own arm (tips at +-1 on x and y), one per arm.
TEST(StructureReeb, NodeCentroidsSitOnTheirPatches) {
  const Surface s = test::plus_star();
  const Mesh mesh = Mesh::from_surface(s);
  const auto g = graph_of(s, Function::Geodesic, true);
  ASSERT_EQ(g.nodes.size(), 5u);
  const std::vector<Vec3> c = structure::node_centroids(mesh, g);
  ASSERT_EQ(c.size(), 5u);
  EXPECT_LT(c[0].norm(), 0.05);
  std::vector<int> arms;  // 0: +x, 1: -x, 2: +y, 3: -y
  for (int k = 1; k < 5; ++k) {
    EXPECT_GT(c[k].head<2>().norm(), 0.4) << k;
    EXPECT_LT(c[k].head<2>().norm(), 1.0) << k;
    EXPECT_LT(std::abs(c[k].z()), 0.05) << k;
    arms.push_back(std::abs(c[k].x()) > std::abs(c[k].y()) ? (c[k].x() > 0 ? 0 : 1) : (c[k].y() > 0 ? 2 : 3));
  }
  std::sort(arms.begin(), arms.end());
  EXPECT_EQ(arms, (std::vector<int>{0, 1, 2, 3}));
  // A graph of another mesh is refused, not read out of bounds.
  const Mesh small = Mesh::from_surface(test::capsule(0.5, 0.3, 0.15));
  EXPECT_THROW(structure::node_centroids(small, g), InputError);
}

TEST(StructureReeb, TorusOfGenusOneGivesAValidGraph) {
  const Surface s = synth::bumpy_torus(48, 16);
  for (Function f : {Function::Centroid, Function::Geodesic}) {
    SCOPED_TRACE(structure::to_string(f));
    const auto g = graph_of(s, f, false);
    expect_valid_graph(g, s.num_faces());
    EXPECT_GE(g.nodes.size(), 2u);
    EXPECT_FALSE(g.plateau);
  }
}

TEST(StructureReeb, SeveralComponentsStayApart) {
  Surface s = test::capsule(1.0, 0.3, 0.08);
  const Surface b = test::icosphere(3, 0.5);
  const int offset = s.num_vertices();
  for (const Vec3& p : b.vertices) s.vertices.push_back(p + Vec3(0, 3, 0));
  for (const Tri& t : b.faces) s.faces.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
  const int first_faces = s.num_faces() - b.num_faces();
  for (Function f : {Function::Centroid, Function::Geodesic}) {
    SCOPED_TRACE(structure::to_string(f));
    const auto g = graph_of(s, f, false);
    expect_valid_graph(g, s.num_faces());
    for (const auto& n : g.nodes) {
      const bool first = n.faces.front() < first_faces;
      for (int face : n.faces) EXPECT_EQ(face < first_faces, first);  // no patch spans both
    }
  }
}

TEST(StructureReeb, PlateauOnASphereIsOneNode) {
  // The distance from the centre of a sphere is constant: no level to slice.
  const Surface s = test::icosphere(3);
  const auto g = graph_of(s, Function::Centroid, false);
  EXPECT_TRUE(g.plateau);
  ASSERT_EQ(g.nodes.size(), 1u);
  EXPECT_TRUE(g.arcs.empty());
  ASSERT_EQ(g.warnings.size(), 1u);
  EXPECT_NE(g.warnings[0].find("plateau"), std::string::npos);
  expect_valid_graph(g, s.num_faces());
  // The integral geodesic is near constant too; whatever its heat-method ripples slice, the graph holds.
  expect_valid_graph(graph_of(s, Function::Geodesic, false), s.num_faces());
}

TEST(StructureReeb, DescriptorIsRotationAndScaleInvariant) {
  const Surface s = test::capsule_star({Vec3(1, 0, 0), Vec3(-0.4, 0.8, 0), Vec3(0, 0, 0.6)}, 0.2, 0.08);
  const Mesh m = Mesh::from_surface(s);
  structure::ReebOptions o;
  o.descriptor_samples = 1 << 20;  // every face: exact invariance
  std::vector<int> all(s.num_faces());
  std::iota(all.begin(), all.end(), 0);
  const auto d0 = structure::subpart_descriptor(m, all, o);
  Surface r = s;
  const Eigen::Matrix3d rot = Eigen::AngleAxisd(0.7, Vec3(1, 2, 3).normalized()).toRotationMatrix();
  for (Vec3& p : r.vertices) p = 3.5 * (rot * p) + Vec3(5, -2, 1);
  const auto d1 = structure::subpart_descriptor(Mesh::from_surface(r), all, o);
  ASSERT_EQ(d0.size(), static_cast<std::size_t>(o.descriptor_shells * (o.descriptor_degree + 1)));
  double diff = 0, norm = 0;
  for (std::size_t k = 0; k < d0.size(); ++k) diff += std::pow(d0[k] - d1[k], 2), norm += d0[k] * d0[k];
  EXPECT_LT(std::sqrt(diff / norm), 1e-9);
  // A different shape differs by far more.
  const Surface c = test::capsule(1.0, 0.3, 0.08);
  std::vector<int> call(c.num_faces());
  std::iota(call.begin(), call.end(), 0);
  const auto d2 = structure::subpart_descriptor(Mesh::from_surface(c), call, o);
  diff = 0;
  for (std::size_t k = 0; k < d0.size(); ++k) diff += std::pow(d0[k] - d2[k], 2);
  EXPECT_GT(std::sqrt(diff / norm), 0.05);
}

TEST(StructureReeb, SampledDescriptorIsCloseToTheExactOne) {
  const Surface s = test::plus_star();
  const Mesh m = Mesh::from_surface(s);
  std::vector<int> all(s.num_faces());
  std::iota(all.begin(), all.end(), 0);
  structure::ReebOptions exact;
  exact.descriptor_samples = 1 << 20;
  const auto de = structure::subpart_descriptor(m, all, exact);
  const auto ds = structure::subpart_descriptor(m, all, structure::ReebOptions{});
  double diff = 0, norm = 0;
  for (std::size_t k = 0; k < de.size(); ++k) diff += std::pow(de[k] - ds[k], 2), norm += de[k] * de[k];
  EXPECT_LT(std::sqrt(diff / norm), 0.2);  // measured 0.14 with 512 samples on this star
}

TEST(StructureReeb, FunctionNamesParse) {
  EXPECT_EQ(structure::parse_function("centroid"), Function::Centroid);
  EXPECT_EQ(structure::parse_function("geodesic"), Function::Geodesic);
  EXPECT_THROW(structure::parse_function("height"), InputError);
}

}  // namespace
}  // namespace graft
