#include "core/semantic/descriptor.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/mesh/io.hpp"
#include "core/util/error.hpp"
#include "core/semantic/database.hpp"
#include "tests/support/test_support.hpp"

namespace graft::semantic {
namespace {

// An icosphere labeled by latitude: "North" cap, "belt", "south" cap.
Mesh banded_sphere(int subdivisions) {
  const Surface s = test::icosphere(subdivisions);
  Mesh m = Mesh::from_surface(s, "banded sphere");
  Labels l;
  l.names = {"North", "belt", "south"};
  for (const Tri& t : s.faces) {
    const double z = (s.vertices[t[0]].z() + s.vertices[t[1]].z() + s.vertices[t[2]].z()) / 3.0;
    l.face.push_back(z > 0.5 ? 0 : z < -0.5 ? 2 : 1);
  }
  m.set_labels(l);
  return m;
}

TEST(SemanticDescriptor, IsZeroOnItsOwnLabelAndMatchesArcLength) {
  const Mesh m = banded_sphere(4);
  const Descriptor d = compute_descriptor(m);
  ASSERT_EQ(d.num_labels(), 3);
  ASSERT_EQ(d.num_vertices(), m.num_vertices());
  for (int l = 0; l < 3; ++l) {
    for (int v : m.label_vertices(l)) ASSERT_EQ(d.distance(v, l), 0.0) << "label " << l << " vertex " << v;
  }
  // The south pole is (pi/2 + asin(z_cap)) away from the north cap, z_cap being the cap's
  // lowest vertex height; check it against the arc to within the polyhedral approximation.
  const Surface s = m.to_surface();
  int south = 0;
  double zmin_cap = 1;
  for (int v = 0; v < s.num_vertices(); ++v) {
    if (s.vertices[v].z() < s.vertices[south].z()) south = v;
  }
  for (int v : m.label_vertices(0)) zmin_cap = std::min(zmin_cap, s.vertices[v].z());
  const double arc = M_PI / 2 + std::asin(zmin_cap);
  EXPECT_NEAR(d.distance(south, 0), arc, 0.01 * arc);
}

TEST(SemanticDescriptor, NormalizationsScaleAsDocumented) {
  const Mesh m = banded_sphere(3);
  const Descriptor d = compute_descriptor(m, {geodesic::Method::Heat});
  const Eigen::MatrixXd mx = d.normalized(Normalization::MaxPerLabel);
  for (int l = 0; l < 3; ++l) EXPECT_NEAR(mx.col(l).maxCoeff(), 1.0, 1e-12);
  const Eigen::MatrixXd ar = d.normalized(Normalization::SqrtArea);
  EXPECT_NEAR(ar(5, 1) * std::sqrt(d.area), d.distance(5, 1), 1e-12);
  EXPECT_EQ(parse_normalization("area"), Normalization::SqrtArea);
  EXPECT_THROW(parse_normalization("bogus"), InputError);
}

TEST(SemanticDescriptor, UnlabeledMeshIsAnError) {
  const Mesh m = Mesh::from_surface(test::icosphere(1), "plain");
  EXPECT_THROW(compute_descriptor(m), InputError);
}

TEST(SemanticDescriptor, AbsentLabelsAreInfiniteInTheLabelSpace) {
  const Mesh m = banded_sphere(2);
  const Descriptor d = compute_descriptor(m, {geodesic::Method::Heat});
  const std::vector<std::string> space = {"belt", "north", "south", "tail"};
  const Eigen::MatrixXd a = aligned_descriptor(d, space, Normalization::None);
  ASSERT_EQ(a.cols(), 4);
  EXPECT_EQ(a(0, 1), d.distance(0, 0));  // "North" matched to "north"
  EXPECT_TRUE(std::isinf(a(0, 3)));
}

TEST(SemanticDescriptor, DisconnectedLabelIsInfinite) {
  Surface s = test::octahedron();
  const Surface t = test::octahedron();
  for (const auto& p : t.vertices) s.vertices.push_back(p + Vec3(4, 0, 0));
  for (const auto& f : t.faces) s.faces.push_back({f[0] + 6, f[1] + 6, f[2] + 6});
  Mesh m = Mesh::from_surface(s, "two octahedra");
  Labels l;
  l.names = {"left", "right"};
  for (int f = 0; f < 16; ++f) l.face.push_back(f < 8 ? 0 : 1);
  m.set_labels(l);
  const Descriptor d = compute_descriptor(m);
  EXPECT_EQ(d.distance(0, 0), 0.0);
  EXPECT_TRUE(std::isinf(d.distance(0, 1)));
  EXPECT_TRUE(std::isinf(d.distance(7, 0)));
}

// The same surface meshed twice gives nearly the same exact descriptor (METHOD §5): on a mesh
// and its 1-to-4 midpoint subdivision, at the original vertices.
void expect_resolution_robust(const Mesh& coarse) {
  const Surface s = coarse.to_surface();
  std::vector<int> parent;
  const Surface fine_s = test::midpoint_subdivide(s, &parent);
  Mesh fine = Mesh::from_surface(fine_s, coarse.origin + " subdivided");
  Labels l = coarse.labels();
  Labels fl;
  fl.names = l.names;
  for (int f : parent) fl.face.push_back(l.face[f]);
  fine.set_labels(fl);
  const Descriptor a = compute_descriptor(coarse), b = compute_descriptor(fine);
  double largest = 0, worst = 0, sum = 0;
  long count = 0;
  for (int k = 0; k < a.num_labels(); ++k) {
    for (int v = 0; v < a.num_vertices(); ++v) {
      if (!std::isfinite(a.distance(v, k))) continue;
      largest = std::max(largest, a.distance(v, k));
      const double e = std::abs(a.distance(v, k) - b.distance(v, k));
      worst = std::max(worst, e);
      sum += e;
      ++count;
    }
  }
  const double mean = sum / count;
  ::testing::Test::RecordProperty("worst_rel", std::to_string(worst / largest));
  ::testing::Test::RecordProperty("mean_rel", std::to_string(mean / largest));
  std::printf("%s: %d -> %d vertices, worst %.2e mean %.2e of the largest distance %.3f\n", coarse.origin.c_str(),
              coarse.num_vertices(), fine.num_vertices(), worst / largest, mean / largest, largest);
  EXPECT_LT(worst, 1e-2 * largest);
  EXPECT_LT(mean, 1e-4 * largest);
}

TEST(SemanticDescriptor, ExactIsResolutionRobustOnASphere) { expect_resolution_robust(banded_sphere(5)); }

TEST(SemanticDescriptor, ExactIsResolutionRobustOnPsbHuman) {
  const auto psb = test::psb_dir();
  if (psb.empty()) GTEST_SKIP() << "../shared/data/psb is absent";
  expect_resolution_robust(load_mesh(psb / "Human" / "1.off"));
}

}  // namespace
}  // namespace graft::semantic
