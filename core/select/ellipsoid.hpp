#pragma once
// The axis-aligned ellipsoid in descriptor space that stands for a painted region (Léon et al.
// 2016, Sec. 5; METHOD §2): initialized on the selection's mean descriptor (Eq. 2), then fitted
// with COBYLA so that the selected vertices fall inside and their k-ring falls outside.
#include <Eigen/Core>
#include <string>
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
  // label the mesh lacks gives no evidence either way, as in the author's code). The database
  // query decides what absent labels mean on a target (QueryIndex, AbsentLabel).
  double q(const double* d, long stride = 1) const;
};

// Which energy the fit minimizes (METHOD §2; docs/RETRIEVAL.md compares them).
enum class Energy {
  Code,      // (sqrt(q) - 1)^2 for each misclassified vertex (the author's code): separates the sets
  Paper,     // (sqrt(q) - 1)^2 for each correctly classified vertex (the paper's text)
  Balanced,  // Graft's: area-weighted, class-balanced squared hinge with a wide margin (selected
             // vertices pulled towards the center, ring vertices pushed beyond 1 + margin, so the
             // boundary settles midway between them), axes in log scale
};
// The energy `graft query` and the GUI use, chosen by `graft eval retrieval` (docs/RETRIEVAL.md).
inline constexpr Energy kDefaultEnergy = Energy::Balanced;
const char* to_string(Energy e);
Energy parse_energy(const std::string& name);  // "code" | "paper" | "balanced"; throws InputError

struct FitOptions {
  int k_ring = 3;                  // rings of negatives around the selection
  Energy energy = kDefaultEnergy;  // what to minimize
  double xtol_rel = 1e-3;          // COBYLA's relative tolerance on the axes (the author's value)
  double min_axis = 1e-4;          // lower bound of every axis, in descriptor units
  int max_evaluations = 5000;      // COBYLA's budget
  // Balanced only.
  double margin = 0.2;             // selected vertices should reach sqrt(q) <= 1 - margin, ring ones >= 1 + margin
                                   // (0.2 chosen on the sub-part protocol, docs/RETRIEVAL.md)
  double growth = 0.0;             // reward per unit of mean log axis for larger ellipsoids (measured: hurts)
  bool fit_center = false;         // optimize the center too (measured: the selection's mean is better)
  double max_axis_factor = 100.0;  // upper bound of the axes, times the hypersphere radius
  // COBYLA's tolerance on the log axes (0.1% of each axis; a coarser one stops before the axes
  // have grown, docs/RETRIEVAL.md).
  double xtol_log = 1e-3;
  double ftol_rel = 0.0;         // and on the energy (0 = off: a relative stop ends far from the optimum)
  int max_rows_per_class = 512;  // larger selections / rings are subsampled evenly (the weights of the
                                 // skipped rows go to the kept ones); 0 = every row
  int start_sweeps = 2;          // balanced, fixed center: coordinate sweeps over a grid of log axes
                                 // before COBYLA (0 = start COBYLA from the hypersphere)
  double start_grid = 0.25;      // grid step of the sweeps in log axis units
  double polish_step = 0.125;    // COBYLA's initial step after the sweeps (0.5 from the hypersphere)
  double polish_xtol = 1e-2;     // and its tolerance on the log axes (xtol_log without the sweeps)
  int polish_evaluations = 600;  // and its budget (max_evaluations without the sweeps)
  // Balanced, fixed center: a prior on the axes from the painting's own extent, no axis beyond
  // extent_prior x (the largest |d_i - p_i| over the painting and its ring) + extent_floor
  // (normalized units; 0 = off, the fit before issue 15). Without it a dimension flat over the
  // painting and its ring (d_tail = 0 all over a disk on a tail) grows to its bound and stops
  // constraining the answer. 2 and 0.02 chosen on the generated database, checked on PSB
  // (docs/RETRIEVAL.md).
  double extent_prior = 2.0;
  double extent_floor = 0.02;
};

// Eq. 2: p = mean descriptor of S, every axis r = the largest distance from p to a descriptor
// of S. Dimensions infinite anywhere on S are left unconstrained. Throws InputError on an empty
// selection or when no dimension is finite on it.
Ellipsoid hypersphere(const Eigen::MatrixXd& descriptor, const std::vector<int>& selection);

// The fitted ellipsoid. `descriptor` is the source mesh's (vertices x label space), normalized.
Ellipsoid fit_ellipsoid(const Mesh& mesh, const Eigen::MatrixXd& descriptor, const std::vector<int>& selection,
                        const FitOptions& options = {});

// The Balanced energy of axes `a` and center `p` (fitted dimensions only) on rows of squared
// descriptors: `d` (rows x dims) holds descriptors of the selection first (`positives` rows),
// then of its ring; `w` the per-row weights (each class summing to 1). Exposed for tests.
double balanced_energy(const Eigen::MatrixXd& d, const Eigen::VectorXd& w, int positives, const Eigen::VectorXd& p,
                       const Eigen::VectorXd& a, double margin, double growth, double r0);

}  // namespace graft::select
