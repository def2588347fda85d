#pragma once
// Labeling a mesh with a model: per-face label probabilities from the classifiers, the labeling
// energy (Eq. 1-3) and its minimization by alpha-beta swaps; and the accuracy of a labeling.
#include <Eigen/Dense>
#include <vector>

#include "core/label/graph_cut.hpp"
#include "core/label/model_types.hpp"

namespace graft::label {

// P(l | x) per face: softmax over labels of twice the boosted scores (2F is the log-odds); with
// context, the normalized geometric mean of both stages' softmax.
Eigen::MatrixXd probabilities(const Model& model, const PreparedMesh& mesh);
LabelingEnergy labeling_energy(const Model& model, const PreparedMesh& mesh, const Eigen::MatrixXd& prob,
                               const EnergyParams& params);

struct LabelResult {
  std::vector<int> labels;  // graph-cut labeling (Eq. 1 without the inter-mesh term)
  std::vector<int> unary;   // most probable label per face
  Eigen::MatrixXd prob;
  double energy = 0.0;
  int sweeps = 0;
};
LabelResult apply(const Model& model, const PreparedMesh& mesh);
LabelResult apply(const Model& model, const PreparedMesh& mesh, const Eigen::MatrixXd& prob,
                  const EnergyParams& params);

// The per-face softmax of one classifier stage (twice the boosted scores: 2F is the log-odds).
Eigen::MatrixXd stage_probabilities(const std::vector<GentleBoost>& classifiers, const FeatureMatrix& X);
// The mesh's features followed by the contextual label features of the probabilities `P1`.
FeatureMatrix with_context(const PreparedMesh& mesh, const Eigen::MatrixXd& P1);

// Area-weighted fraction of faces labeled like the truth (faces with truth -1 ignored).
double labeling_accuracy(const std::vector<double>& area, const std::vector<int>& truth,
                         const std::vector<int>& predicted);
// Eq. 5 of van Kaick et al. 2011 for a pair (S, T): over all face pairs (i in S, j in T), weighted
// by a_i a_j, the fraction where "same predicted label" agrees with "same true label".
double pair_accuracy(const std::vector<double>& area_s, const std::vector<int>& truth_s, const std::vector<int>& pred_s,
                     const std::vector<double>& area_t, const std::vector<int>& truth_t,
                     const std::vector<int>& pred_t);

}  // namespace graft::label
