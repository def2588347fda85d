#include "core/semantic/descriptor_spectral.hpp"

#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <Spectra/SymEigsShiftSolver.h>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <vector>

namespace graft::semantic {

namespace {

using SpectralSparse = Eigen::SparseMatrix<double>;

// (A - sigma I)^-1 for Spectra's shift-invert mode by a sparse LDL^T: A is symmetric positive
// semi-definite, so with sigma < 0 the shifted matrix is positive definite, and LDL^T is several
// times faster than the LU that Spectra's own SparseSymShiftSolve uses.
class SpectralShiftSolve {
 public:
  using Scalar = double;
  explicit SpectralShiftSolve(const SpectralSparse& a) : a_(a) {}
  Eigen::Index rows() const { return a_.rows(); }
  Eigen::Index cols() const { return a_.cols(); }
  void set_shift(double sigma) {
    SpectralSparse identity(a_.rows(), a_.cols());
    identity.setIdentity();
    solver_.compute(a_ - sigma * identity);
    if (solver_.info() != Eigen::Success) throw std::runtime_error("spectral signature: factorization failed");
  }
  void perform_op(const double* x_in, double* y_out) const {
    Eigen::Map<Eigen::VectorXd>(y_out, a_.rows()) = solver_.solve(Eigen::Map<const Eigen::VectorXd>(x_in, a_.rows()));
  }

 private:
  const SpectralSparse& a_;
  Eigen::SimplicialLDLT<SpectralSparse> solver_;
};

// Each column replaced by the area-weighted share of the surface with a lower value (ties share
// the mean rank), so that it lies in [0, 1] on every mesh.
void spectral_to_quantiles(Eigen::MatrixXd& columns, const Eigen::VectorXd& mass) {
  const long n = columns.rows();
  const double total = mass.sum();
  std::vector<long> order(static_cast<std::size_t>(n));
  for (long c = 0; c < columns.cols(); ++c) {
    std::iota(order.begin(), order.end(), 0L);
    std::sort(order.begin(), order.end(), [&](long a, long b) { return columns(a, c) < columns(b, c); });
    double below = 0.0;
    for (long i = 0; i < n;) {
      long j = i;
      double tied = 0.0;
      while (j < n && columns(order[static_cast<std::size_t>(j)], c) == columns(order[static_cast<std::size_t>(i)], c))
        tied += mass[order[static_cast<std::size_t>(j++)]];
      const double q = total > 0.0 ? (below + 0.5 * tied) / total : 0.0;
      for (long k = i; k < j; ++k) columns(order[static_cast<std::size_t>(k)], c) = q;
      below += tied;
      i = j;
    }
  }
}

}  // namespace

LaplaceSpectrum laplace_spectrum(const Surface& surface, int eigenpairs) {
  const int n = surface.num_vertices();
  LaplaceSpectrum out;
  if (n < 8 || eigenpairs < 1) return out;
  // Unit area first: eigenvalues scale as 1 / area, eigenvectors as 1 / sqrt(area).
  double area = 0.0;
  for (const Tri& f : surface.faces)
    area +=
        0.5 *
        (surface.vertices[f[1]] - surface.vertices[f[0]]).cross(surface.vertices[f[2]] - surface.vertices[f[0]]).norm();
  const double s = area > 0.0 ? 1.0 / std::sqrt(area) : 1.0;
  Eigen::VectorXd mass = Eigen::VectorXd::Zero(n);
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(12 * surface.faces.size());
  for (const Tri& f : surface.faces) {
    const Vec3 p[3] = {s * surface.vertices[f[0]], s * surface.vertices[f[1]], s * surface.vertices[f[2]]};
    const double area2 = (p[1] - p[0]).cross(p[2] - p[0]).norm();
    const double longest =
        std::max({(p[1] - p[0]).squaredNorm(), (p[2] - p[1]).squaredNorm(), (p[0] - p[2]).squaredNorm()});
    if (!(area2 > 1e-14 * longest)) continue;  // no area, no say (as in the heat method's Laplacian)
    for (int c = 0; c < 3; ++c) {
      const Vec3 e1 = p[(c + 1) % 3] - p[c], e2 = p[(c + 2) % 3] - p[c];
      // The cotangent stiffness matrix is positive semi-definite whatever the signs of its
      // weights (it is the Dirichlet energy of piecewise-linear functions), so obtuse
      // triangles need no intrinsic Delaunay flips for an eigenproblem.
      const double w = 0.5 * e1.dot(e2) / area2;
      const int i = f[(c + 1) % 3], j = f[(c + 2) % 3];
      entries.emplace_back(i, j, -w);
      entries.emplace_back(j, i, -w);
      entries.emplace_back(i, i, w);
      entries.emplace_back(j, j, w);
      mass[f[c]] += area2 / 6.0;
    }
  }
  // A vertex on no face with area: unit mass and no stiffness (an eigenvalue 0 of its own).
  for (int v = 0; v < n; ++v)
    if (!(mass[v] > 0.0)) mass[v] = 1.0;
  SpectralSparse stiffness(n, n);
  stiffness.setFromTriplets(entries.begin(), entries.end());
  // With a diagonal M the problem is the standard one for M^-1/2 L M^-1/2, phi = M^-1/2 y.
  const Eigen::VectorXd inv_sqrt = mass.cwiseSqrt().cwiseInverse();
  const SpectralSparse a = inv_sqrt.asDiagonal() * stiffness * inv_sqrt.asDiagonal();
  const int nev = std::min(eigenpairs, n - 2);
  const int ncv = std::min(n, std::max(2 * nev + 1, 20));
  SpectralShiftSolve op(a);
  // sigma just below 0 keeps the shifted matrix positive definite (lambda_0 = 0 is an eigenvalue).
  Spectra::SymEigsShiftSolver<SpectralShiftSolve> solver(op, nev, ncv, -1e-3);
  solver.init();
  solver.compute(Spectra::SortRule::LargestMagn, 1000, 1e-8);
  if (solver.info() != Spectra::CompInfo::Successful) throw std::runtime_error("spectral signature: Lanczos failed");
  const Eigen::VectorXd values = solver.eigenvalues();
  const Eigen::MatrixXd vectors = solver.eigenvectors();
  std::vector<int> order(static_cast<std::size_t>(values.size()));
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(), [&](int x, int y) { return values[x] < values[y]; });
  out.values.resize(values.size());
  out.vectors.resize(n, values.size());
  for (int k = 0; k < values.size(); ++k) {
    out.values[k] = std::max(0.0, values[order[static_cast<std::size_t>(k)]]);
    out.vectors.col(k) = inv_sqrt.cwiseProduct(vectors.col(order[static_cast<std::size_t>(k)]));
  }
  return out;
}

Eigen::MatrixXd spectral_signature(const Surface& surface, SpectralKind kind, const SpectralOptions& options) {
  const int n = surface.num_vertices();
  const int scales = std::max(1, options.scales);
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(n, scales);
  const LaplaceSpectrum spectrum = laplace_spectrum(surface, options.eigenpairs);
  const long k = spectrum.values.size();
  if (k < 3) return out;
  // The constant modes (one per connected component) carry no place: eigenvalues near 0.
  const double top = spectrum.values[k - 1];
  long first = 0;
  while (first < k && spectrum.values[first] <= 1e-8 * top) ++first;
  if (first >= k - 1) return out;
  const Eigen::MatrixXd squared = spectrum.vectors.middleCols(first, k - first).array().square().matrix();
  const Eigen::VectorXd lambda = spectrum.values.segment(first, k - first);
  const double lo = std::log(lambda[0]), hi = std::log(lambda[lambda.size() - 1]);
  Eigen::VectorXd weights(lambda.size());
  for (int j = 0; j < scales; ++j) {
    const double u = scales == 1 ? 0.5 : static_cast<double>(j) / (scales - 1);
    if (kind == SpectralKind::Heat) {
      // t from 4 ln 10 / lambda_k (the highest mode decayed to 1e-4) to 4 ln 10 / lambda_1.
      const double t = std::exp(std::log(4.0 * std::log(10.0)) - (hi + u * (lo - hi)));
      weights = (-t * lambda.array()).exp().matrix();
    } else {
      const double sigma = 7.0 * (hi - lo) / 100.0;
      const double e = lo + 2.0 * sigma + u * std::max(0.0, hi - lo - 4.0 * sigma);
      weights = (-(lambda.array().log() - e).square() / (2.0 * sigma * sigma)).exp().matrix();
    }
    out.col(j) = squared * weights;
  }
  Eigen::VectorXd mass = Eigen::VectorXd::Zero(n);
  for (const Tri& f : surface.faces) {
    const double a = (surface.vertices[f[1]] - surface.vertices[f[0]])
                         .cross(surface.vertices[f[2]] - surface.vertices[f[0]])
                         .norm() /
                     6.0;
    for (int c = 0; c < 3; ++c) mass[f[c]] += a;
  }
  spectral_to_quantiles(out, mass);
  return out;
}

}  // namespace graft::semantic
