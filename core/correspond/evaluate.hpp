#pragma once
// The paper's measures on meshes with generated ground truth: zero-error accuracy (the share of
// vertices mapped exactly onto their reference vertex) and the Princeton protocol (Kim et al.
// 2011, "Blended intrinsic maps"): geodesic error on the reference over sqrt(area), the share
// within 0.1 and 0.25, for argmax, LAP, and LAP plus refinement.
#include <nlohmann/json.hpp>

#include <utility>
#include <vector>

#include "core/correspond/correspond.hpp"
#include "core/correspond/train.hpp"

namespace graft::correspond {

struct MethodScore {
  double zero_error = 0;  // share of vertices exactly right
  double within_01 = 0;   // geodesic error <= 0.1 sqrt(area)
  double within_025 = 0;
  double mean_error = 0;  // mean geodesic error over sqrt(area)
};

struct SplitScore {
  MethodScore argmax, argmax_refined, lap, lap_refined;
  int meshes = 0;
  long vertices = 0;
  double network_ms = 0, lap_ms = 0, refinement_ms = 0;  // totals over the meshes
  nlohmann::json to_json() const;
};

// Maps every mesh onto the model's reference and scores it against `reference`'s ground truth.
SplitScore evaluate_on_meshes(const Network& net, const CorrespondModel& model, const GroundTruthMesh& reference,
                              const std::vector<GroundTruthMesh>& meshes);

}  // namespace graft::correspond

namespace graft::correspond {

// The Princeton protocol on real meshes without dense ground truth (METHOD §5): the landmarks of
// select::find_landmarks (named alike on every mesh of a category) carried from A to B by the
// map; the error of a landmark occurrence is the distance along B's edges from its image to the
// nearest occurrence of the same landmark on B (so mirror partners count), over sqrt(area(B)).
struct LandmarkScore {
  int pairs = 0;
  int points = 0;
  double within_01 = 0, within_025 = 0, mean_error = 0;
  double mean_pair_ms = 0;
};
LandmarkScore evaluate_landmarks(const Network& net, const CorrespondModel& model,
                                 const std::vector<std::pair<const Mesh*, const Mesh*>>& pairs,
                                 const MapOptions& options = {});

}  // namespace graft::correspond
