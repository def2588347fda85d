#pragma once
// The labeling energy of van Kaick et al. 2011 (Eq. 1-3) over the faces of a mesh and its
// minimization by alpha-beta swap graph cuts (Boykov, Veksler and Zabih 2001), each swap a
// Boykov-Kolmogorov max-flow from Boost.Graph. Swap, not expansion: the label compatibilities L(l,
// l') learned from training meshes are not a metric.
#include <Eigen/Core>
#include <array>
#include <vector>

namespace graft::label {

struct LabelingEnergy {
  Eigen::MatrixXd unary;                 // node x label cost U(i, l) (Eq. 2)
  std::vector<std::array<int, 2>> arcs;  // pairs of nodes
  std::vector<double> weight;            // per arc, >= 0: the bracket of Eq. 3 (or sigma of Eq. 4)
  Eigen::MatrixXd compat;                // label x label L(l, l') >= 0, L(l, l) = 0

  int num_nodes() const { return static_cast<int>(unary.rows()); }
  int num_labels() const { return static_cast<int>(unary.cols()); }
  double value(const std::vector<int>& labels) const;
};

struct SwapResult {
  std::vector<int> labels;
  std::vector<double> energies;  // the energy before the first sweep, then after each sweep
  int sweeps = 0;
};

// Starts from `initial` (argmin of the unary cost when empty) and sweeps over every label pair
// until a sweep lowers the energy by less than a relative 1e-9, or `max_sweeps`. A swap move is
// kept only if it does not raise the energy, so the energy never increases.
SwapResult alpha_beta_swap(const LabelingEnergy& energy, std::vector<int> initial = {}, int max_sweeps = 6);

// argmin over labels of the unary cost, per node.
std::vector<int> unary_labels(const Eigen::MatrixXd& unary);

}  // namespace graft::label
