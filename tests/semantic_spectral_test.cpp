#include "core/semantic/descriptor_spectral.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "tests/support/test_support.hpp"

namespace graft::semantic {
namespace {

// The sphere's spectrum is known: on a unit-area sphere (radius r, 4 pi r^2 = 1) the eigenvalues
// are l (l + 1) / r^2 = 4 pi l (l + 1), with multiplicity 2l + 1.
TEST(SemanticSpectral, SphereSpectrumMatchesTheSphericalHarmonics) {
  const Surface s = test::icosphere(4, 3.0);  // radius 3: the unit-area scaling is checked too
  const LaplaceSpectrum spectrum = laplace_spectrum(s, 16);
  ASSERT_EQ(spectrum.values.size(), 16);
  EXPECT_NEAR(spectrum.values[0], 0.0, 1e-6);
  const double pi = std::acos(-1.0);
  // l = 0, 1, 2 only: Lanczos may miss copies of an eigenvalue as degenerate as the sphere's
  // l = 3 (seven), and the icosahedral mesh splits it; a real mesh has no such degeneracy.
  for (int k = 1; k < 9; ++k) {
    const int l = k < 4 ? 1 : 2;
    EXPECT_NEAR(spectrum.values[k], 4.0 * pi * l * (l + 1), 0.02 * 4.0 * pi * l * (l + 1)) << "eigenvalue " << k;
  }
}

// A rigid motion and a uniform scale of the mesh leave the signature where it was: it depends on
// the surface's intrinsic shape only, so a creature posed or sized otherwise reads the same.
TEST(SemanticSpectral, SignaturesAreInvariantToRigidMotionAndUniformScale) {
  // A lumpy sphere without a symmetry: mirror-symmetric vertices have equal signatures, and
  // rounding would order such ties differently on the moved copy.
  Surface s = test::icosphere(4);
  for (Vec3& p : s.vertices)
    p *= 1.0 + 0.25 * std::sin(3.0 * p.x() + 0.5) * std::cos(2.0 * p.y() + 0.3) + 0.15 * p.z() * p.z() + 0.1 * p.x();
  Surface moved = s;
  const Eigen::Matrix3d rotation =
      (Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()) * Eigen::AngleAxisd(2.1, Eigen::Vector3d::UnitZ()))
          .toRotationMatrix();
  for (Vec3& p : moved.vertices) p = 2.5 * (rotation * p) + Vec3(4.0, -1.0, 0.5);
  for (const SpectralKind kind : {SpectralKind::Heat, SpectralKind::Wave}) {
    const Eigen::MatrixXd a = spectral_signature(s, kind);
    const Eigen::MatrixXd b = spectral_signature(moved, kind);
    ASSERT_EQ(a.rows(), s.num_vertices());
    ASSERT_EQ(a.cols(), SpectralOptions{}.scales);
    ASSERT_EQ(b.rows(), a.rows());
    ASSERT_EQ(b.cols(), a.cols());
    // Quantiles lie in [0, 1] and spread over it (a signature that is not constant).
    EXPECT_GE(a.minCoeff(), 0.0);
    EXPECT_LE(a.maxCoeff(), 1.0);
    for (long c = 0; c < a.cols(); ++c) EXPECT_GT(a.col(c).maxCoeff() - a.col(c).minCoeff(), 0.9) << "scale " << c;
    // Equal up to the solver's tolerance: a few near-tied vertices may swap ranks.
    EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 0.01) << (kind == SpectralKind::Heat ? "heat" : "wave");
    EXPECT_LT((a - b).cwiseAbs().mean(), 1e-3) << (kind == SpectralKind::Heat ? "heat" : "wave");
  }
}

TEST(SemanticSpectral, TinyMeshGetsZeroColumns) {
  const Surface s = test::octahedron();
  const Eigen::MatrixXd sig = spectral_signature(s, SpectralKind::Heat);
  ASSERT_EQ(sig.rows(), 6);
  EXPECT_EQ(sig.cwiseAbs().maxCoeff(), 0.0);
}

}  // namespace
}  // namespace graft::semantic
