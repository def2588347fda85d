#pragma once
// The axis-aligned ellipsoid in descriptor space that stands for a painted region (seed 002,
// Sec. 5; METHOD §2): centered on the selection's mean descriptor, its semi-axes fitted with
// COBYLA so that the selected vertices fall inside and their k-ring falls outside.
#include <Eigen/Core>
#include <vector>

#include "core/mesh/mesh.hpp"

namespace graft::select {

struct Ellipsoid {
  Eigen::VectorXd center;  // p, one entry per dimension of the label space
  Eigen::VectorXd axes;    // a_i > 0; +inf for dimensions the ellipsoid does not constrain
  int evaluations = 0;     // energy evaluations COBYLA used (0 for the hypersphere)
  double energy = 0.0;     // the final energy

  int dims() const { return static_cast<int>(center.size()); }
  // q = sum_i (d_i - p_i)^2 / a_i^2 over the constrained dimensions where d_i is finite (a
  // label the mesh lacks gives no evidence either way, as in the author's code).
  double q(const double* d, long stride = 1) const;
};

// Which reading of Eq. 3-4 to minimize (METHOD §2).
enum class Energy {
  Code,   // (sqrt(q) - 1)^2 for each misclassified vertex (the author's code): separates the sets
  Paper,  // (sqrt(q) - 1)^2 for each correctly classified vertex (the paper's text)
};
const char* to_string(Energy e);
Energy parse_energy(const std::string& name);  // "code" | "paper"; throws InputError

struct FitOptions {
  int k_ring = 3;               // rings of negatives around the selection
  Energy energy = Energy::Code; // the reading of Eq. 3-4
  double xtol_rel = 1e-3;       // COBYLA's relative tolerance on the axes (the author's value)
  double min_axis = 1e-4;       // lower bound of every axis, in descriptor units
  int max_evaluations = 5000;   // COBYLA's budget
};

// Eq. 2: p = mean descriptor of S, every axis r = the largest distance from p to a descriptor
// of S. Dimensions infinite anywhere on S are left unconstrained. Throws InputError on an empty
// selection or when no dimension is finite on it.
Ellipsoid hypersphere(const Eigen::MatrixXd& descriptor, const std::vector<int>& selection);

// The fitted ellipsoid. `descriptor` is the source mesh's (vertices x label space), normalized.
Ellipsoid fit_ellipsoid(const Mesh& mesh, const Eigen::MatrixXd& descriptor, const std::vector<int>& selection,
                        const FitOptions& options = {});

}  // namespace graft::select
