#pragma once
// Training a correspondence model on meshes with generated ground truth (core/synth's canonical
// coordinates, `<stem>_canonical.csv` beside each mesh): every vertex's class is the reference
// vertex on the same bone nearest in the family's rest pose (synth::nearest_canonical), exact
// for the FAUST-shaped split (split.hpp), where it is the vertex's own index.
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "core/correspond/model.hpp"
#include "core/correspond/network.hpp"
#include "core/mesh/mesh.hpp"
#include "core/synth/canonical.hpp"

namespace graft::correspond {

namespace fs = std::filesystem;

// A mesh with its labels and canonical coordinates.
struct GroundTruthMesh {
  fs::path path;
  Mesh mesh;
  synth::CanonicalCoords canonical;
};
// Throws InputError naming the file if the mesh or its `<stem>_canonical.csv` is missing or bad.
GroundTruthMesh load_ground_truth_mesh(const fs::path& mesh_path);
// Every mesh under `dir` (recursive, sorted by path) that has canonical coordinates.
std::vector<fs::path> ground_truth_meshes(const fs::path& dir);

struct CorrespondTrainOptions {
  TrainOptions net;  // steps, rate, Topo-Loss lambda, ...
  FeatureKind features = FeatureKind::Labels;
  Architecture architecture = Architecture::SingleScale;
  int neighbours = 6;   // the paper's 6
  int kernels = 32;     // M
  fs::path checkpoint;  // written every checkpoint_every steps (empty: none)
  int checkpoint_every = 200;
  // Continue from `checkpoint` if it exists: its weights, step and Adam state (a version-1
  // checkpoint has no Adam state; its moments restart, with a warning).
  bool resume = false;
  // With resume and no checkpoint: continue this finished model (its weights, step and loss log;
  // Adam's moments restart, with a warning). Empty: none.
  fs::path finished;
  std::function<void(const StepLoss&)> on_step;
};

// Trains on `train` with `reference` (one of them or another mesh) as the classes.
CorrespondModel train_correspond_model(const std::vector<GroundTruthMesh>& train, const GroundTruthMesh& reference,
                                       const CorrespondTrainOptions& options);

// Per vertex of `mesh`, its reference vertex (-1: none on its bone).
std::vector<int> ground_truth_targets(const GroundTruthMesh& reference, const GroundTruthMesh& mesh);

}  // namespace graft::correspond
