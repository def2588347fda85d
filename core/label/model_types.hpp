#pragma once
// The learned labeling model (van Kaick et al. 2011, "Prior Knowledge for Part Correspondence",
// Sec. 4-5): one GentleBoost classifier per label (one-vs-all), optionally a first stage for the
// contextual label features, the assignment classifier of the joint labeling's feature pairing,
// the label compatibilities seen on the training meshes, and the energy weights found by grid
// search on held-out training meshes. Training is train.hpp, labeling apply.hpp, the file
// model_file.hpp (docs/MODEL_FORMAT.md).
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/label/assignment.hpp"
#include "core/label/face_graph.hpp"
#include "core/label/features.hpp"
#include "core/label/gentle_boost.hpp"
#include "core/mesh/mesh.hpp"

namespace graft::label {

// What labeling needs of one mesh, computed once (features are the expensive part).
struct PreparedMesh {
  Surface surface;
  FaceGraph graph;
  FeatureMatrix features;
  SourceGeometry sources;  // for the contextual label features
  double feature_ms = 0.0;
};
PreparedMesh prepare(const Surface& surface, const FeatureOptions& options);

// Weights of the pairwise term of Eq. 3: L(l_i, l_j) [lambda alpha_ij + mu l_ij], with
// alpha_ij = (edge length / sqrt(area)) * crease(dihedral angle) (cheap to cut along concave
// creases, where parts meet) and l_ij = edge length / sqrt(area). The unary term is
// (a_i / area) * -log P (Eq. 2), so both terms are independent of scale and resolution.
struct EnergyParams {
  double lambda = 0.01;  // dihedral-angle term
  double mu = 0.0;       // plain edge-length term
  double nu = 0.0;       // inter-mesh term of joint labeling (Eq. 4)
};

struct Model {
  std::vector<std::string> labels;  // label index -> name (as first spelled in training)
  FeatureOptions features;
  BoostOptions boost;
  // One per label. With context (stage1 not empty) they read the features followed by the
  // contextual label features of stage1's probabilities.
  std::vector<GentleBoost> classifiers;
  std::vector<GentleBoost> stage1;  // one per label, on the features alone; empty: no context
  AssignmentModel assignment;       // feature pairing for joint labeling (Sec. 5)
  Eigen::MatrixXd compat;           // L(l, l'), symmetric, zero diagonal
  EnergyParams params;
  nlohmann::json info;  // training meshes, grid search, timings (informative only)

  int find(const std::string& name) const;  // by name, case-insensitively, or -1
};

// The mesh's labels in the model's label space. Throws InputError, naming the mesh, the labels
// the model lacks and the model's labels, when the mesh needs labels the model does not have.
std::vector<int> model_labels_of(const Model& model, const Labels& labels, const std::string& origin);
// The labeling in the model's names, ready for save_psb_labels.
Labels to_labels(const Model& model, const std::vector<int>& face_labels);

}  // namespace graft::label
