#pragma once
// The placement prior of sized answers (docs/RETRIEVAL.md): where a painted region sits on its
// mesh, in a frame that the source and a target share, tells apart places the label distances
// see alike (the chest and the back). The frame comes from the labels: each label's area centroid
// and those of its main connected parts (the two hands), laid on the target's by a weighted
// orthogonal Procrustes fit (Schoenemann 1966, "A generalized solution of the orthogonal
// Procrustes problem"), reflections allowed, since the protocols count a mirror partner as the
// same place and a left hand may answer a right one.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/semantic/placement_frame.hpp"

namespace graft::select {

// The frame of each mesh (semantic::placement_frame, which the store keeps too).
using semantic::PlacedPart;
using semantic::placement_frame;
using semantic::PlacementFrame;

// Where a painted region sits: its area centroid (normalized), the label holding most of its
// painted area and the part of it nearest that centroid, the radius of a disk of its area.
struct PaintedPlacement {
  bool valid = false;
  Eigen::Vector3d at = Eigen::Vector3d::Zero();
  int label = -1;  // label-space column
  int part = -1;   // into frame.parts[label]; -1: the label as a whole
  double radius = 0.0;
  PlacementFrame frame;  // the source's
};

// How the placement is carried to the target.
enum class PlacementFrom {
  Mesh,  // the centroid mapped by the fitted rotation or reflection
  Part,  // relative to its part (or label): the offset from the part's centroid, mapped by the
         // rotation, scaled by the square root of the two parts' area ratio, added to the matched
         // part's centroid on the target (articulated meshes: a hand moves with its arm)
};
const char* to_string(PlacementFrom f);
PlacementFrom parse_placement_from(const std::string& name);  // "mesh" | "part"; throws InputError

// The painted placement on a target, in the target's normalized coordinates: one point per
// alignment kept (the best assignment of paired parts, left and right, and its mirror swap, which
// a symmetric mesh fits as well; both stand for the place and its mirror partner). Empty when the
// two meshes share fewer than three labels or the fit is degenerate: no prior.
std::vector<Eigen::Vector3d> map_placement(const PaintedPlacement& painted, const PlacementFrame& target,
                                           PlacementFrom from);

// What an answer the prior could not place adds to its regions' mean q: the capped term, as if it
// lay beyond the cap. Mean q ranks answers across meshes, and an unplaced answer (a mesh sharing
// too few labels with the painted one) would otherwise outrank every placed one. 0 without a
// prior or without a cap.
double unplaced_rank_term(const PaintedPlacement& painted, double weight, double floor, double cap);

}  // namespace graft::select
