#pragma once
// The learned feature pairing of van Kaick et al. 2011, Sec. 5: candidate assignments between the
// faces of two meshes, and the GentleBoost classifier that tells correct assignments (both faces
// carry the same label) from wrong ones.
//
// Candidates: for each individual shape descriptor (a group of feature columns: PCA, curvature or
// normal spread at one scale, shape diameter, average geodesic distance, geodesic shape context),
// the k = 10 faces of T nearest to a face of S in that descriptor alone; the union over the
// descriptors is the face's candidate set. Each candidate is described by the vector of its
// per-descriptor distances (the paper's similarities are their inverses; boosted stumps on
// quantile bins do not change under a monotone transform, so the two give the same classifier).
// Given two query meshes, the classifier's confidence sigma = P(true) ranks the candidates and the
// top 20 % become the inter-mesh arcs of Eq. 4.
#include <array>
#include <string>
#include <vector>

#include "core/label/features.hpp"
#include "core/label/gentle_boost.hpp"

namespace graft::label {

// One descriptor: the feature columns [begin, end).
struct Descriptor {
  std::string name;  // e.g. "pca@0.05", "sdf", "gsc"
  int begin = 0, end = 0;
};
// The descriptors of feature_names(options), in column order.
std::vector<Descriptor> descriptors(const FeatureOptions& options);

struct AssignmentOptions {
  int candidates = 10;         // k nearest faces per face and descriptor (the paper: k = 10)
  double keep = 0.2;           // fraction of a pair's candidates kept as inter-mesh arcs (20 %)
  int max_faces = 3000;        // faces of each mesh considered (evenly subsampled)
  int training_rows = 200000;  // candidate assignments drawn for training, over all mesh pairs
  int max_pairs = 30;          // ordered pairs of training meshes used (at random beyond that)
};

struct AssignmentModel {
  std::vector<Descriptor> descriptors;
  std::vector<float> scale;  // per feature column: standard deviation over the training faces
  GentleBoost classifier;    // on per-descriptor distances; > 0: same label
  AssignmentOptions options;
  bool trained = false;  // false: the model has none (docs/MODEL_FORMAT.md says when)
};

// A candidate assignment of face i of S to face j of T.
struct Candidates {
  std::vector<std::array<int, 2>> pairs;
  FeatureMatrix distance;  // pairs x descriptors (RMS over the standardized columns)
};
// Candidates from every face in `faces_s` (rows of S) to the faces in `faces_t` (rows of T).
Candidates candidate_assignments(const AssignmentModel& model, const FeatureMatrix& S, const std::vector<int>& faces_s,
                                 const FeatureMatrix& T, const std::vector<int>& faces_t);

// A training mesh for the assignment classifier: its features and a label per face (-1: none).
struct AssignmentExample {
  const FeatureMatrix* features = nullptr;
  const std::vector<int>* labels = nullptr;
};
// Trains on ordered pairs of distinct examples (at least two needed; otherwise untrained).
// True and false assignments get equal total weight, every mesh pair the same weight.
AssignmentModel train_assignments(const FeatureOptions& features, const std::vector<AssignmentExample>& examples,
                                  const BoostOptions& boost, const AssignmentOptions& options, unsigned seed);

// The inter-mesh arcs of a query pair: the top `keep` of the candidates by confidence, each with
// sigma = P(true) = 1 / (1 + exp(-2F)). Throws InputError when the model is untrained.
struct InterArc {
  int s = 0, t = 0;
  double sigma = 0.0;
};
std::vector<InterArc> inter_mesh_arcs(const AssignmentModel& model, const FeatureMatrix& S, const FeatureMatrix& T);

// Faces 0, step, 2 step, ... of n, at most `most` of them.
std::vector<int> evenly_spaced(int n, int most);

}  // namespace graft::label
