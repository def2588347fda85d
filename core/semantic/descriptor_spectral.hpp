#pragma once
// Label-free spectral point signatures, for dimensions beside the label distances: the heat
// kernel signature (Sun, Ovsjanikov and Guibas 2009, "A concise and provably informative
// multi-scale signature based on heat diffusion") at a few times tied to the spectrum, which
// makes it scale-invariant in the sense of Bronstein and Kokkinos 2010 ("Scale-invariant heat
// kernel signatures for non-rigid shape recognition"), and the wave kernel signature (Aubry,
// Schlickewei and Cremers 2011, "The wave kernel signature: a quantum mechanical approach to
// shape analysis"). Both from the smallest eigenpairs of the cotangent Laplacian, found by
// Spectra (shift-invert Lanczos). Intrinsic: they depend on edge lengths only.
#include <Eigen/Core>

#include "core/mesh/surface.hpp"

namespace graft::semantic {

enum class SpectralKind { Heat, Wave };

struct SpectralOptions {
  int eigenpairs = 64;  // smallest eigenpairs of L phi = lambda M phi (the first, constant, one included)
  int scales = 4;       // times (heat) or energies (wave), log-spaced over the spectrum found
};

// The generalized eigenproblem L phi = lambda M phi of the cotangent Laplacian L and the lumped
// mass M (a third of the incident triangle areas), the surface scaled to unit area first (so the
// values do not depend on the mesh's units). Ascending eigenvalues; M-orthonormal eigenvectors
// (n x k). Fewer pairs than asked on a mesh with fewer vertices; none below 8 vertices.
struct LaplaceSpectrum {
  Eigen::VectorXd values;
  Eigen::MatrixXd vectors;
};
LaplaceSpectrum laplace_spectrum(const Surface& surface, int eigenpairs);

// n x options.scales. Column j is the signature at the j-th time or energy, mapped to the
// area-weighted quantile of its value on this mesh (0 at the lowest, 1 at the highest): the
// rank of a place among the mesh's own values, so columns compare across meshes whatever the
// spectrum's overall level. Heat times t_j log-spaced between 4 ln 10 / lambda_k and
// 4 ln 10 / lambda_1 (the first non-zero eigenvalue); wave energies log-spaced over
// [log lambda_1, log lambda_k] (two variances in from each end) with the paper's variance
// 7 (e_k - e_1) / 100. Zeros when the mesh has too few vertices for a spectrum.
Eigen::MatrixXd spectral_signature(const Surface& surface, SpectralKind kind, const SpectralOptions& options = {});

}  // namespace graft::semantic
