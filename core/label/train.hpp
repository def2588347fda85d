#pragma once
// Training a labeling model on labeled meshes: the per-label classifiers (with the contextual
// second stage), the label compatibilities, the assignment classifier, and the energy weights
// chosen by grid search on held-out training meshes.
#include <string>
#include <vector>

#include "core/label/model_types.hpp"
#include "core/util/progress.hpp"

namespace graft::label {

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

}  // namespace graft::label
