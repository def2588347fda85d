// The semantics every solver shares: +inf where unreachable, 0 at sources, InputError on bad
// indices, no crash on isolated vertices, degenerate faces, holes, empty source sets.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <thread>

#include "core/geodesic/geodesic.hpp"
#include "core/util/error.hpp"
#include "tests/support/geodesic_fixtures.hpp"

namespace geo = graft::geodesic;

namespace {

using graft::testing::kInf;
const geo::Method kMethods[] = {geo::Method::Exact, geo::Method::Heat, geo::Method::ExactCgal};
const char* name(geo::Method m) { return m == geo::Method::Exact ? "exact" : m == geo::Method::Heat ? "heat" : "cgal"; }

// Two unit spheres side by side (two components) and one isolated vertex at the end.
graft::Surface two_spheres_and_a_loner() {
  graft::Surface a = graft::testing::icosphere(2, 0.2, 1);
  const int n = a.num_vertices();
  graft::Surface s = a;
  for (const auto& v : a.vertices) s.vertices.push_back(v + graft::Vec3(5, 0, 0));
  for (const auto& t : a.faces) s.faces.push_back({t[0] + n, t[1] + n, t[2] + n});
  s.vertices.push_back(graft::Vec3(0, 9, 0));
  return s;
}

TEST(GeodesicRobustness, OtherComponentAndIsolatedVertexAreInfinite) {
  const graft::Surface s = two_spheres_and_a_loner();
  const int n = (s.num_vertices() - 1) / 2;
  for (geo::Method m : kMethods) {
    const auto d = geo::distance(s, {0, 3}, m);
    ASSERT_EQ(d.size(), s.vertices.size());
    EXPECT_EQ(d[0], 0.0) << name(m);
    for (int v = 0; v < n; ++v) EXPECT_TRUE(std::isfinite(d[v])) << name(m) << " vertex " << v;
    for (int v = n; v < 2 * n + 1; ++v) EXPECT_EQ(d[v], kInf) << name(m) << " vertex " << v;
    // A source on each component, and the isolated vertex as a source of its own.
    const auto both = geo::distance(s, {0, n, 2 * n}, m);
    for (int v = 0; v < 2 * n; ++v) EXPECT_TRUE(std::isfinite(both[v])) << name(m) << " vertex " << v;
    EXPECT_EQ(both[2 * static_cast<std::size_t>(n)], 0.0) << name(m);
    const auto one = geo::distance(s, {0}, m);  // the second sphere is a copy of the first
    EXPECT_NEAR(both[n + 7], one[7], 1e-9) << name(m);
  }
}

TEST(GeodesicRobustness, EmptySourcesAreAllInfinite) {
  const graft::Surface s = graft::testing::icosphere(1, 0.0, 1);
  for (geo::Method m : kMethods)
    for (double d : geo::distance(s, {}, m)) EXPECT_EQ(d, kInf) << name(m);
}

TEST(GeodesicRobustness, BadIndicesThrowInputErrorNamingThem) {
  const graft::Surface s = graft::testing::icosphere(1, 0.0, 1);
  for (geo::Method m : kMethods) {
    try {
      geo::distance(s, {0, 42}, m);
      ADD_FAILURE() << name(m) << ": no throw";
    } catch (const graft::InputError& e) {
      EXPECT_NE(std::string(e.what()).find("42"), std::string::npos) << e.what();
    }
    EXPECT_THROW(geo::distance(s, {-1}, m), graft::InputError) << name(m);
  }
  graft::Surface broken = s;
  broken.faces[3][1] = 99;
  try {
    geo::ExactSolver solver(broken);
    ADD_FAILURE() << "no throw";
  } catch (const graft::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("face 3"), std::string::npos) << e.what();
  }
  EXPECT_THROW(geo::HeatSolver{broken}, graft::InputError);
  EXPECT_THROW(geo::ExactReferenceSolver{broken}, graft::InputError);
}

TEST(GeodesicRobustness, DegenerateFacesAndHolesDoNotBreakIt) {
  graft::Surface plane = graft::testing::jittered_plane(12, 0.3, 2);
  // A hole: drop the faces around the middle.
  std::vector<graft::Tri> kept;
  for (const auto& t : plane.faces) {
    const graft::Vec3 c = (plane.vertices[t[0]] + plane.vertices[t[1]] + plane.vertices[t[2]]) / 3.0;
    if ((c - graft::Vec3(0.5, 0.5, 0)).norm() > 0.2) kept.push_back(t);
  }
  plane.faces = kept;
  // Degenerate faces: a zero-area sliver (three collinear vertices), a face with a repeated
  // vertex, and a vertex duplicated at the position of another.
  const int a = static_cast<int>(plane.vertices.size());
  plane.vertices.push_back(graft::Vec3(2.0, 0.0, 0.0));
  plane.vertices.push_back(graft::Vec3(2.5, 0.0, 0.0));
  plane.vertices.push_back(graft::Vec3(3.0, 0.0, 0.0));
  plane.faces.push_back({a, a + 1, a + 2});
  plane.faces.push_back({0, 0, 1});
  plane.faces.push_back({1, 13, 13});
  for (geo::Method m : kMethods) {
    const auto d = geo::distance(plane, {0}, m);
    EXPECT_EQ(d[0], 0.0) << name(m);
    // Across the hole, the distance to the far corner exceeds the straight line.
    const int far = 12 * 13 + 12;
    EXPECT_TRUE(std::isfinite(d[far])) << name(m);
    EXPECT_GT(d[far], 0.95 * std::sqrt(2.0)) << name(m);
    for (double x : d) EXPECT_FALSE(std::isnan(x)) << name(m);
  }
  // On the hole's boundary, exact equals CGAL.
  const auto e = graft::testing::compare(geo::distance(plane, {0}, geo::Method::Exact),
                                         geo::distance(plane, {0}, geo::Method::ExactCgal));
  EXPECT_LT(e.max, 1e-9 * e.largest);
}

TEST(GeodesicRobustness, FaceOrientationDoesNotMatter) {
  const graft::Surface s = graft::testing::icosphere(3, 0.3, 12);
  graft::Surface mixed = s;
  for (std::size_t f = 0; f < mixed.faces.size(); f += 3) std::swap(mixed.faces[f][1], mixed.faces[f][2]);
  for (geo::Method m : kMethods) {
    if (m == geo::Method::ExactCgal) continue;  // CGAL's halfedge mesh refuses mixed orientation
    const auto e = graft::testing::compare(geo::distance(mixed, {4, 90}, m), geo::distance(s, {4, 90}, m));
    EXPECT_LT(e.max, m == geo::Method::Exact ? 1e-12 : 2e-2 * e.largest) << name(m);
  }
}

TEST(GeodesicRobustness, SolversAreSafeToShareAcrossThreads) {
  const graft::Surface s = graft::testing::icosphere(3, 0.3, 8);
  const geo::ExactSolver exact(s);
  const geo::HeatSolver heat(s);
  const auto e1 = exact.distance({1}), e2 = exact.distance({200});
  const auto h1 = heat.distance({1}), h2 = heat.distance({200});
  std::vector<double> r[4];
  std::thread t0([&] {
    r[0] = exact.distance({1});
    r[2] = heat.distance({1});
  });
  std::thread t1([&] {
    r[1] = exact.distance({200});
    r[3] = heat.distance({200});
  });
  t0.join();
  t1.join();
  EXPECT_EQ(r[0], e1);
  EXPECT_EQ(r[1], e2);
  EXPECT_EQ(r[2], h1);
  EXPECT_EQ(r[3], h2);
}

}  // namespace
