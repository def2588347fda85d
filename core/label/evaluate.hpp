#pragma once
// Labeled folders as training and test data, and the accuracy protocol of METHOD §5 / van Kaick et
// al. 2011 Sec. 6: Eq. 5 per pair of test meshes of a category, its mean per category, beside the
// area-weighted per-mesh accuracy, for the joint labeling of the pair, the single-mesh graph-cut
// labeling and the unary term alone.
#include <nlohmann/json.hpp>

#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "core/label/model.hpp"

namespace graft::label {

struct LabeledMesh {
  fs::path path;
  std::string category;  // folder relative to the dataset root (PSB: Human, FourLeg, ...)
  Labels labels;         // the mesh's own names
  PreparedMesh prepared;
  // Meshes of one creature (a generated database's `_lo` and `_hi` twins, manifest.json's
  // `same_creature_as`) share this key, so that a split never puts one in training and its twin
  // in the test set; else the mesh's own path.
  std::string creature;
};

struct Dataset {
  fs::path dir;
  std::vector<LabeledMesh> meshes;    // sorted by path
  std::vector<std::string> warnings;  // unlabeled or broken files, skipped
};

// Creature keys (LabeledMesh::creature) from the manifest.json of a generated database in `dir`
// or a folder above it: each mesh file, as an absolute path, to the first of it and its
// `same_creature_as` files. Empty without a manifest; one that cannot be read only costs the
// grouping, with a warning, since the meshes themselves are still valid data.
std::map<fs::path, std::string> creature_keys(const fs::path& dir, std::vector<std::string>& warnings);

// Loads every labeled mesh under `dir` (recursively) and computes its features, one mesh after
// another (each in parallel inside). Throws InputError if nothing labeled is found.
Dataset load_dataset(const fs::path& dir, const FeatureOptions& options, const ProgressFn& progress = {},
                     const std::vector<std::string>& only_categories = {});

// Label names over the meshes given (first spelling of each case-insensitive name), sorted by
// key so that the model's label order is stable.
std::vector<std::string> label_space(const std::vector<const LabeledMesh*>& meshes);
// Training examples in the space of `names`.
std::vector<Example> examples(const std::vector<const LabeledMesh*>& meshes, const std::vector<std::string>& names);

struct MeshScore {
  std::string path, category;
  int faces = 0;
  double accuracy = 0, accuracy_unary = 0;  // area-weighted fraction of correct faces
  double label_ms = 0;                      // classifiers + graph cut (features excluded)
  double feature_ms = 0;
  std::vector<int> labels, unary, truth;  // in the model's label space
};

struct CategoryScore {
  std::string category;
  int meshes = 0, pairs = 0;
  double faces_mean = 0;
  double eq5 = 0, eq5_unary = 0;            // mean over test pairs (and splits)
  double accuracy = 0, accuracy_unary = 0;  // mean over test meshes (and splits)
  // The joint labeling of each test pair (Sec. 5, Eq. 1 with the inter-mesh term): Eq. 5 of the
  // pair, and the area-weighted accuracy of its two meshes, means over the pairs. NaN when the
  // model has no assignment classifier.
  double eq5_joint = 0, accuracy_joint = 0;
  double joint_ms = 0;             // mean per pair: feature pairing + joint graph cut (classifiers excluded)
  double inter_arcs = 0;           // mean per pair
  std::vector<double> nu;          // the model's nu, per split (one value with --model)
  std::vector<double> lambda, mu;  // likewise
  std::vector<bool> context;       // whether the model has two stages (contextual features)
  // Cross-validation only: each split's model labels, those of its training meshes.
  std::vector<std::vector<std::string>> split_labels;
  double train_ms = 0;  // mean per split
  // Cross-validation only: the category's labels, and the graph-cut labeling's confusion
  // (rows: true label, columns: predicted), area fractions averaged over the test meshes.
  std::vector<std::string> labels;
  std::vector<std::vector<double>> confusion;
};

// One test pair: Eq. 5 of its graph-cut, unary and joint labelings (the last NaN without an
// assignment classifier).
struct PairScore {
  std::string category, a, b;  // mesh paths
  int split = 0;               // 1-based; 0 with --model
  double eq5 = 0, eq5_unary = 0, eq5_joint = 0, accuracy_joint = 0;
  int inter_arcs = 0;
};

struct Evaluation {
  std::vector<MeshScore> meshes;
  std::vector<PairScore> pairs;
  std::vector<CategoryScore> categories;
  nlohmann::json to_json() const;
};

// Labels every mesh of the dataset with the model and scores it. A mesh with labels the model
// lacks is an InputError naming both.
Evaluation evaluate(const Model& model, const Dataset& data);

struct SplitOptions {
  int splits = 5;               // repetitions, each a fresh random split
  double train_fraction = 0.6;  // of each category's meshes (van Kaick et al. 2011: 60 % / 40 %)
  // Split k shuffles with seed + 7919 k and trains with seed + k. 1, the default, gave the
  // development splits every design choice was scored on (docs/LABELING.md); other seeds give
  // splits no choice has seen.
  unsigned seed = 1;
  TrainOptions train;
};

struct Split {
  std::vector<const LabeledMesh*> train, test;
};
// Split `split` (0-based) of one category's meshes: a random train_fraction of them to train on
// (at least one, leaving at least two to test), whole creatures at a time. Empty when the
// meshes cannot be split so (fewer than three, or fewer than two creatures).
Split split_category(const std::vector<const LabeledMesh*>& meshes, const SplitOptions& options, int split);

// The paper's protocol (van Kaick et al. 2011) inside each category: train on a random 60 % (the
// model itself keeps a quarter of those aside for its grid search), label the other 40 %, Eq. 5
// over the test pairs; repeated `splits` times. Categories that split_category cannot split are
// skipped. The label space is the training meshes' own: a test face whose label no training mesh
// has counts as wrong (no model could have predicted it), as it would on a new mesh.
Evaluation cross_validate(const Dataset& data, const SplitOptions& options, const ProgressFn& progress = {});

}  // namespace graft::label
