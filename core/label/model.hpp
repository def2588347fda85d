#pragma once
// Learned labeling (seed 000, Sec. 4-5): a model holds one GentleBoost classifier per label
// (one-vs-all), the assignment classifier of the joint labeling's feature pairing, the label
// compatibilities seen on the training meshes, and the energy weights found by grid search on
// held-out training meshes. Models are versioned JSON files.
#include <nlohmann/json.hpp>

#include <filesystem>
#include <string>
#include <vector>

#include "core/label/assignment.hpp"
#include "core/label/face_graph.hpp"
#include "core/label/features.hpp"
#include "core/label/gentle_boost.hpp"
#include "core/label/graph_cut.hpp"
#include "core/mesh/mesh.hpp"
#include "core/util/progress.hpp"

namespace graft::label {

namespace fs = std::filesystem;

inline constexpr const char* kModelFormat = "graft-label-model";
// Version 2 added the assignment classifier and nu. A version 1 file still loads (its
// classifiers, compatibilities, lambda and mu are unchanged) for single-mesh labeling; joint
// labeling with it is an InputError asking to train again. Version 3 added the symmetry
// columns (FeatureOptions::symmetry, saved with the feature options): a version 1 or 2 file
// without the key computes the 57 columns it was trained on, and an older graft refuses a
// version 3 file by its version instead of misreading its columns. Version 4 added the
// contextual label features (context.hpp): a first-stage classifier per label, "context" in the
// file; null, or absent before version 4, for a model without them. Version 5 added the spin
// image columns (FeatureOptions::spin, saved like "symmetry"; a version 1-4 file computes the
// columns it was trained on, without them).
inline constexpr int kModelVersion = 5;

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
  std::vector<GentleBoost> stage1;       // one per label, on the features alone; empty: no context
  AssignmentModel assignment;            // feature pairing for joint labeling (Sec. 5)
  Eigen::MatrixXd compat;                // L(l, l'), symmetric, zero diagonal
  EnergyParams params;
  nlohmann::json info;  // training meshes, grid search, timings (informative only)

  int find(const std::string& name) const;  // by name, case-insensitively, or -1
};

struct TrainOptions {
  FeatureOptions features;
  BoostOptions boost;
  int max_faces_per_mesh = 4000;   // random training faces drawn from each mesh
  double holdout_fraction = 0.25;  // training meshes kept aside to choose lambda and mu
  std::vector<double> lambdas{0.0, 0.005, 0.01, 0.02, 0.04, 0.08, 0.16, 0.32};
  std::vector<double> mus{0.0, 0.02, 0.08};
  // After lambda and mu (the paper's two-level search): nu, scored by the joint labeling of pairs
  // of held-out meshes. Ties go to the smaller nu, so nu = 0 (no inter-mesh term) unless the
  // inter-mesh arcs help on the held-out meshes.
  std::vector<double> nus{0.0, 0.1, 0.2, 0.5, 1.0, 2.0, 4.0};
  AssignmentOptions assignment;
  // Contextual label features (context.hpp): a second classifier stage that learns from
  // first-stage probabilities of meshes the first stage was not trained on (cross-fitted over
  // `context_folds` folds of the training meshes), as it will meet them on a new mesh. `on`
  // (default): always, given two training meshes; `off`: never; `choose`: the grid search keeps
  // the second stage only if it labels the held-out meshes better than the first alone (on PSB,
  // two held-out meshes choose no better than always: see docs/LABELING.md).
  enum class Context { off, choose, on };
  Context context = Context::on;
  int context_folds = 3;
  // Default on. Off: no assignment classifier and no nu (stays 0), for a model that only labels
  // single meshes (the application's Label); joint labeling with it is then an error.
  bool joint = true;
  unsigned seed = 1;
  ProgressFn progress;  // called per trained stage
};

// One training mesh: its prepared data and a label per face in the model's label space (-1:
// unlabeled, ignored).
struct Example {
  const PreparedMesh* mesh = nullptr;
  std::vector<int> labels;
  std::string name;
};

// Throws InputError without examples or with fewer than two labels.
Model train(const std::vector<std::string>& label_names, const std::vector<Example>& examples,
            const TrainOptions& options);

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

// Versioned, atomic. load_model throws InputError naming the file for an unreadable or corrupt
// file, another format or another version.
void save_model(const Model& model, const fs::path& path);
Model load_model(const fs::path& path);

// The mesh's labels in the model's label space. Throws InputError, naming the mesh, the labels
// the model lacks and the model's labels, when the mesh needs labels the model does not have.
std::vector<int> model_labels_of(const Model& model, const Labels& labels, const std::string& origin);
// The labeling in the model's names, ready for save_psb_labels.
Labels to_labels(const Model& model, const std::vector<int>& face_labels);

// Area-weighted fraction of faces labeled like the truth (faces with truth -1 ignored).
double labeling_accuracy(const std::vector<double>& area, const std::vector<int>& truth,
                         const std::vector<int>& predicted);
// Eq. 5 of seed 000 for a pair (S, T): over all face pairs (i in S, j in T), weighted by
// a_i a_j, the fraction where "same predicted label" agrees with "same true label".
double pair_accuracy(const std::vector<double>& area_s, const std::vector<int>& truth_s,
                     const std::vector<int>& pred_s, const std::vector<double>& area_t,
                     const std::vector<int>& truth_t, const std::vector<int>& pred_t);

}  // namespace graft::label
