// ExactSolver against analytic distances, against itself (multi-source, refinement) and
// against CGAL's exact solver.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "core/geodesic/geodesic.hpp"
#include "core/util/error.hpp"
#include "tests/support/geodesic_fixtures.hpp"

namespace geo = graft::geodesic;
using graft::testing::compare;

namespace {

using graft::testing::kInf;

TEST(GeodesicExact, SphereMatchesArcLength) {
  const graft::Surface sphere = graft::testing::icosphere(5, 0.3, 7);  // 10242 vertices, radius 1
  const std::vector<double> d = geo::ExactSolver(sphere).distance({0});
  std::vector<double> arc(d.size());
  for (std::size_t v = 0; v < d.size(); ++v)
    arc[v] = std::acos(std::clamp(sphere.vertices[0].dot(sphere.vertices[v]), -1.0, 1.0));
  const auto e = compare(d, arc);
  std::printf("sphere %zu vertices: mean error %.3g, max %.3g of the largest distance %.4f\n", d.size(),
              e.mean / e.largest, e.max / e.largest, e.largest);
  EXPECT_EQ(d[0], 0.0);
  EXPECT_LT(e.mean, 1e-3 * e.largest);
  EXPECT_LT(e.max, 5e-3 * e.largest);
}

TEST(GeodesicExact, IrregularPlaneMatchesEuclideanWhereDijkstraDoesNot) {
  const graft::Surface plane = graft::testing::jittered_plane(40, 0.35, 3);  // 1681 vertices
  const int source = 20 * 41 + 20;                                           // the center
  const std::vector<double> d = geo::ExactSolver(plane).distance({source});
  const std::vector<double> graph = graft::testing::edge_dijkstra(plane, {source});
  std::vector<double> euclid(d.size());
  for (std::size_t v = 0; v < d.size(); ++v) euclid[v] = (plane.vertices[v] - plane.vertices[source]).norm();
  const auto e = compare(d, euclid), g = compare(graph, euclid);
  std::printf("plane %zu vertices: exact mean %.3g max %.3g; Dijkstra mean %.3g max %.3g (of %.4f)\n", d.size(),
              e.mean / e.largest, e.max / e.largest, g.mean / g.largest, g.max / g.largest, e.largest);
  EXPECT_LT(e.mean, 1e-3 * e.largest);
  EXPECT_LT(e.max, 1e-6 * e.largest);   // a plane has no curvature: window propagation is exact
  EXPECT_GT(g.mean, 2e-2 * g.largest);  // the edge graph is several percent off
}

TEST(GeodesicExact, MultiSourceIsMinimumOfSingleSources) {
  const graft::Surface sphere = graft::testing::icosphere(3, 0.4, 11);
  const geo::ExactSolver solver(sphere);
  const std::vector<int> sources = {3, 100, 257, 400, 641};
  const std::vector<double> multi = solver.distance(sources);
  std::vector<double> lowest(multi.size(), kInf);
  for (int s : sources) {
    const auto d = solver.distance({s});
    for (std::size_t v = 0; v < d.size(); ++v) lowest[v] = std::min(lowest[v], d[v]);
  }
  const auto e = compare(multi, lowest);
  std::printf("multi-source on %zu vertices: max difference %.3g\n", multi.size(), e.max);
  EXPECT_LT(e.max, 1e-12 * e.largest + 1e-14);
  for (int s : sources) EXPECT_EQ(multi[s], 0.0);
}

namespace {

// Distances from `sources` on `surface` and from `fine_sources` on its midpoint subdivision, on
// the original vertices (which come first in the fine mesh and keep their indices).
void expect_same_on_subdivision(const graft::Surface& surface, const std::vector<int>& face_label,
                                bool fine_label_sources, const std::string& what) {
  const graft::Surface fine = graft::testing::midpoint_subdivide(surface);
  std::vector<int> fine_label;
  for (int l : face_label) fine_label.insert(fine_label.end(), 4, l);
  const std::vector<int> coarse_sources = graft::testing::label_vertices(surface, face_label, 1);
  const std::vector<int> fine_sources =
      fine_label_sources ? graft::testing::label_vertices(fine, fine_label, 1) : coarse_sources;
  const auto coarse_d = geo::ExactSolver(surface).distance(coarse_sources);
  auto fine_d = geo::ExactSolver(fine).distance(fine_sources);
  fine_d.resize(coarse_d.size());
  const auto e = compare(fine_d, coarse_d);
  std::printf("%s: %zu -> %zu vertices, mean difference %.3g, max %.3g of the largest %.4f\n", what.c_str(),
              coarse_d.size(), fine.vertices.size(), e.mean / e.largest, e.max / e.largest, e.largest);
  EXPECT_LT(e.max, 1e-2 * e.largest);
  EXPECT_LT(e.mean, 1e-4 * e.largest);
}

}  // namespace

// The solver alone: the same sources on both meshes. The cap is coarse (642 vertices), where the
// midpoints of the label's edges would move the source set by itself by 1e-2 of the largest
// distance, so the fine mesh keeps the coarse sources.
TEST(GeodesicExact, SameOnMidpointSubdivisionOfASphereCap) {
  const graft::Surface surface = graft::testing::icosphere(3, 0.4, 5);
  std::vector<int> face_label;
  for (const auto& t : surface.faces) face_label.push_back(surface.vertices[t[0]].z() > 0.6 ? 1 : 0);
  expect_same_on_subdivision(surface, face_label, false, "sphere cap");
}

// As the descriptor uses a label: its vertices are the sources on both meshes (the fine mesh adds
// the midpoints of the label's edges, 1/4 of an edge from the coarse sources on a 4.7k-vertex
// Human). A test of its own, so that without ../shared it skips instead of testing the cap twice.
TEST(GeodesicExact, SameOnMidpointSubdivisionOfPsbHumanHead) {
  const std::string psb = graft::testing::psb_dir();
  if (psb.empty()) GTEST_SKIP() << "no PSB data under GRAFT_SHARED_DIR=" << GRAFT_SHARED_DIR;
  const auto labeled = graft::testing::read_psb(psb + "/Human/1.off", psb + "/Human/1_labels.txt");
  const int head =
      static_cast<int>(std::find(labeled.names.begin(), labeled.names.end(), "head") - labeled.names.begin());
  ASSERT_LT(head, static_cast<int>(labeled.names.size()));
  std::vector<int> face_label;
  for (int l : labeled.face_label) face_label.push_back(l == head ? 1 : 0);
  expect_same_on_subdivision(labeled.surface, face_label, true, "PSB Human 1 head");
}

TEST(GeodesicExact, MatchesCgalOnPsbHumanEveryLabel) {
  const std::string psb = graft::testing::psb_dir();
  if (psb.empty()) GTEST_SKIP() << "no PSB data under GRAFT_SHARED_DIR=" << GRAFT_SHARED_DIR;
  const auto labeled = graft::testing::read_psb(psb + "/Human/1.off", psb + "/Human/1_labels.txt");
  const geo::ExactSolver ours(labeled.surface);
  const geo::ExactReferenceSolver cgal(labeled.surface);
  for (int l = 0; l < static_cast<int>(labeled.names.size()); ++l) {
    const auto sources = graft::testing::label_vertices(labeled.surface, labeled.face_label, l);
    const auto a = ours.distance(sources), b = cgal.distance(sources);
    const auto e = compare(a, b);
    std::printf("PSB Human 1 (%d vertices), %-8s (%4zu sources): max |ours - CGAL| %.3g of %.4f\n",
                labeled.surface.num_vertices(), labeled.names[l].c_str(), sources.size(), e.max / e.largest, e.largest);
    EXPECT_LT(e.max, 1e-6 * e.largest) << labeled.names[l];
    for (std::size_t v = 0; v < a.size(); ++v) ASSERT_EQ(std::isinf(a[v]), std::isinf(b[v])) << "vertex " << v;
  }
}

TEST(GeodesicExact, MatchesCgalOnGeneratedMeshes) {
  // A jittered sphere (single and many sources) and a plane with a boundary.
  const graft::Surface sphere = graft::testing::icosphere(3, 0.4, 2);
  const graft::Surface plane = graft::testing::jittered_plane(24, 0.4, 9);
  for (const auto& [surface, sources] :
       {std::pair{sphere, std::vector<int>{5}}, std::pair{sphere, std::vector<int>{1, 2, 3, 50, 51, 300}},
        std::pair{plane, std::vector<int>{0}}, std::pair{plane, std::vector<int>{30, 400, 624}}}) {
    const auto e =
        compare(geo::ExactSolver(surface).distance(sources), geo::ExactReferenceSolver(surface).distance(sources));
    std::printf("%d vertices, %zu sources: max |ours - CGAL| %.3g of %.4f\n", surface.num_vertices(), sources.size(),
                e.max / e.largest, e.largest);
    EXPECT_LT(e.max, 1e-9 * e.largest);
  }
}

}  // namespace
