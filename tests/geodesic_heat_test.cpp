// HeatSolver against the exact distance (the sphere's arc, our exact solver on a PSB Human).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/geodesic/geodesic.hpp"
#include "core/geodesic/intrinsic_triangulation.hpp"
#include "tests/support/geodesic_fixtures.hpp"

namespace geo = graft::geodesic;
using graft::testing::compare;

namespace {

TEST(GeodesicHeat, SphereNearArcLength) {
  const graft::Surface sphere = graft::testing::icosphere(5, 0.3, 7);  // 10242 vertices
  // One source, then a cap of sources (the descriptor's case).
  std::vector<int> cap;
  for (int v = 0; v < sphere.num_vertices(); ++v)
    if (sphere.vertices[v].dot(sphere.vertices[0]) > std::cos(0.3)) cap.push_back(v);
  const geo::HeatSolver heat(sphere);
  for (const auto& sources : {std::vector<int>{0}, cap}) {
    const auto d = heat.distance(sources);
    std::vector<double> arc(d.size());
    for (std::size_t v = 0; v < d.size(); ++v) {
      double best = 1e9;
      for (int s : sources)
        best = std::min(best, std::acos(std::clamp(sphere.vertices[s].dot(sphere.vertices[v]), -1.0, 1.0)));
      arc[v] = best;
    }
    const auto e = compare(d, arc);
    std::printf("heat, sphere %zu vertices, %zu sources: mean error %.3g, max %.3g of %.4f (flips %d)\n", d.size(),
                sources.size(), e.mean / e.largest, e.max / e.largest, e.largest, heat.flips());
    EXPECT_LT(e.mean, 2e-2 * e.largest);
    for (int s : sources) EXPECT_EQ(d[s], 0.0);
  }
}

TEST(GeodesicHeat, NearExactOnPsbHuman) {
  const std::string psb = graft::testing::psb_dir();
  if (psb.empty()) GTEST_SKIP() << "no PSB data under GRAFT_SHARED_DIR=" << GRAFT_SHARED_DIR;
  const auto labeled = graft::testing::read_psb(psb + "/Human/1.off", psb + "/Human/1_labels.txt");
  const geo::ExactSolver exact(labeled.surface);
  const geo::HeatSolver heat(labeled.surface);
  geo::HeatOptions neumann_options;
  neumann_options.dirichlet = false;
  const geo::HeatSolver neumann(labeled.surface, neumann_options);
  double worst_mean = 0.0;
  for (int l = 0; l < static_cast<int>(labeled.names.size()); ++l) {
    const auto sources = graft::testing::label_vertices(labeled.surface, labeled.face_label, l);
    const auto ref = exact.distance(sources);
    const auto e = compare(heat.distance(sources), ref);
    const auto n = compare(neumann.distance(sources), ref);
    std::printf("heat vs exact, PSB Human 1 (%d vertices) %-8s: mean %.3g max %.3g (Neumann: mean %.3g max %.3g)\n",
                labeled.surface.num_vertices(), labeled.names[l].c_str(), e.mean / e.largest, e.max / e.largest,
                n.mean / n.largest, n.max / n.largest);
    EXPECT_LT(e.mean, 2e-2 * e.largest) << labeled.names[l];
    worst_mean = std::max(worst_mean, e.mean / e.largest);
  }
  std::printf("worst per-label mean error %.3g (flips %d)\n", worst_mean, heat.flips());
}

TEST(GeodesicHeat, IntrinsicDelaunayHelpsOnSlivers) {
  // A plane of long thin triangles: the cotan Laplacian has negative weights until flipped.
  graft::Surface plane = graft::testing::jittered_plane(30, 0.45, 4);
  for (auto& v : plane.vertices) v.x() *= 8.0;  // stretch: cells become 8:1 slivers
  const int source = 15 * 31 + 15;
  std::vector<double> euclid(plane.vertices.size());
  for (std::size_t v = 0; v < euclid.size(); ++v) euclid[v] = (plane.vertices[v] - plane.vertices[source]).norm();
  const auto with = compare(geo::HeatSolver(plane).distance({source}), euclid);
  geo::HeatOptions no_flips;
  no_flips.intrinsic_delaunay = false;
  const auto without = compare(geo::HeatSolver(plane, no_flips).distance({source}), euclid);
  std::printf("slivers: mean error with intrinsic Delaunay %.3g, without %.3g\n", with.mean / with.largest,
              without.mean / without.largest);
  EXPECT_LT(with.mean, without.mean);
  EXPECT_LT(with.mean, 2e-2 * with.largest);
}

TEST(GeodesicHeat, IntrinsicDelaunayKeepsAreaAndEndsDelaunay) {
  graft::Surface plane = graft::testing::jittered_plane(20, 0.45, 6);
  for (auto& v : plane.vertices) v.x() *= 6.0;
  const auto adjacency = graft::geodesic::detail::build_face_adjacency(plane);
  graft::geodesic::detail::IntrinsicTriangulation tri(plane, adjacency);
  auto area = [&] {
    double sum = 0.0;
    for (const auto& f : tri.faces) sum += 0.5 * graft::geodesic::detail::twice_area(f.len[0], f.len[1], f.len[2]);
    return sum;
  };
  const double before = area();
  tri.make_delaunay();
  EXPECT_GT(tri.flips, 100);
  EXPECT_NEAR(area(), before, 1e-9 * before);
  // Every interior edge: the two opposite angles sum to at most pi (cotangents sum >= 0).
  auto cot = [](double a, double b, double c) {
    return (b * b + c * c - a * a) / (2.0 * graft::geodesic::detail::twice_area(a, b, c));
  };
  int interior = 0;
  for (int f = 0; f < static_cast<int>(tri.faces.size()); ++f)
    for (int k = 0; k < 3; ++k) {
      const int t = tri.faces[f].twin[k];
      if (t < 0) continue;
      const auto& F = tri.faces[f];
      const auto& G = tri.faces[t / 3];
      const int kk = t % 3;
      ASSERT_EQ(G.twin[kk], 3 * f + k);
      EXPECT_NEAR(G.len[kk], F.len[k], 1e-12);
      EXPECT_GE(cot(F.len[k], F.len[(k + 1) % 3], F.len[(k + 2) % 3]) +
                    cot(G.len[kk], G.len[(kk + 1) % 3], G.len[(kk + 2) % 3]),
                -1e-9);
      ++interior;
    }
  EXPECT_GT(interior, 1000);
}

}  // namespace
