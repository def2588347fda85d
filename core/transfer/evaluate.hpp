#pragma once
// The swap benchmark of METHOD §5 on labeled meshes (`graft eval transfer`): within each
// category, every part label swapped between pairs of meshes, as a user would do it (the part's
// vertices painted, the donor found by the query), and each result judged as a user sees it.
#include <functional>
#include <string>
#include <vector>

#include "core/select/query.hpp"
#include "core/transfer/swap.hpp"

namespace graft::transfer {

struct TransferCase {
  std::string group, label;
  int source = -1, target = -1;  // database entries
  int pair = 0;                  // index of the (source, target) pair within its label
  int holes = 0;
  bool refused = false;               // the swap threw, or its result intersects itself
  std::string reason;                 // why refused
  bool clean = false;                 // one closed manifold per input component, no self-intersection
  bool in_place = false;              // clean, and every hole's direction error within the bound
  std::vector<double> direction_deg;  // per hole (SeamReport::direction_deg)
  int components = 0, boundary_loops = 0, self_intersections = 0;
  bool manifold = false;
  double max_gap = 0.0;    // mesh units
  double gap_ratio = 0.0;  // max_gap over the largest hole rim's mean radius
  double align_ms = 0.0, fuse_ms = 0.0;
  int vertices_in = 0, vertices_out = 0;
  int attempt = 1, tries = 1;  // SwapReport::attempts, tries
  int made_intersections = 0;  // intersecting pairs with a face the fusion made or moved
};

struct TransferEvalOptions {
  int pairs = 4;  // (source, target) pairs per category and label
  // Which pairs run: "all", "dev" (even pair indices, for tuning) or "test" (odd ones, reported).
  std::string split = "all";
  double in_place_deg = 40.0;       // METHOD §5
  bool query_region = true;         // the donor from the query (as `graft swap`); false: the target's label
  std::vector<std::string> labels;  // only these labels (keys); empty: every part label
  SwapOptions swap;
  select::FitOptions fit;
};

// A label counts as a part on a mesh when cutting it out removes about its own area (a head, a
// hand, a leg): labels whose removal would take other parts with them (a torso, an upper arm
// between a shoulder and an elbow) are not swaps of one part and are not run.
struct SkippedLabel {
  std::string group, label;
  int mesh = -1;
  std::string reason;
};

struct TransferEvaluation {
  std::vector<TransferCase> cases;
  std::vector<SkippedLabel> skipped;
};

// `group[e]`: the category of database entry e ("" leaves it out). `progress(done, total)` is
// called after each swap when given.
TransferEvaluation evaluate_transfer(const select::QueryIndex& index, const std::vector<std::string>& group,
                                     const TransferEvalOptions& options,
                                     const std::function<void(int, int)>& progress = {});

}  // namespace graft::transfer
