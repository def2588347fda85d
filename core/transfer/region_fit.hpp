#pragma once
// Alignment from the whole region (the step before the rim ICP of align.hpp): the removed part
// and the new part are matched over their whole extent, not only along the seam. A round rim
// matches itself under any twist and many tilts, and its two sides alike, so the rim alone
// cannot say where the new part must point; the removed part, known before it is cut away, can.
//
// Correspondences come from two sources, both free of the meshes' poses:
//  - depth bands: the vertices of each part binned by their distance from the rim (along mesh
//    edges, as a fraction of the part's deepest), the bins' area centroids paired in order. They
//    trace the part's axis from the rim to its tip, so they fix the direction and the tilt;
//  - descriptor pairs: each removed vertex paired with the new part's vertex nearest in
//    (semantic descriptor, depth), standardized per block. They tell the sides of a part apart
//    where the labels around it differ (front and back legs, a face and the back of a head).
// The fit is a weighted rigid transform at the areas' scale (Kabsch), trimmed of the worst
// descriptor pairs over a few rounds, then refined on the parts' shapes (RegionFitOptions).
#include <vector>

#include "core/transfer/align.hpp"

namespace graft::transfer {

struct RegionFit {
  bool ok = false;              // false: a part too small to say anything (fewer than 4 vertices)
  Similarity transform;         // patch (target) coordinates -> input coordinates
  int band_pairs = 0;           // depth bands present on both sides
  int descriptor_pairs = 0;     // descriptor pairs kept after trimming
  double rms = 0.0;             // RMS distance of the kept pairs after the fit, mesh units
  double shape_distance = 0.0;  // mean nearest-point distance of the parts after the shape ICP
  int twist = 0;                // the twist step whose shape ICP was kept
};

struct RegionFitOptions {
  int bands = 8;              // depth bins from the rim to the tip
  int max_samples = 256;      // removed vertices paired by descriptor (a stride over the part)
  int max_candidates = 2048;  // new-part vertices they are matched against
  double keep = 0.6;          // share of descriptor pairs kept by each trimming round
  int rounds = 4;             // fit, trim, refit
  double band_weight = 0.5;   // the bands' share of the total pair weight
  // Then the shape: a rigid ICP of the removed part's points onto the new part's (nearest points,
  // both ways, trimmed), from the fit above turned round the part's axis in `twists` steps. Of
  // the runs that still point within `max_turn_deg` of the fit, the best shape fit is kept, its
  // near ties told apart by the pairs' residual: the shape fixes the roll the axis and the
  // descriptors leave free (a hand's flat side).
  int twists = 6;
  int shape_iterations = 8;
  int shape_samples = 160;  // points of each part in the shape ICP
  double max_turn_deg = 25.0;
  double shape_tolerance = 0.05;  // runs this close to the best shape fit are told apart by their pairs
};

// `ring`: the patch ring the new part starts at (Eq. 5-6); vertices inside it are the new part.
// `scale`: the uniform scale applied to the patch (the coarse area ratio), kept fixed here.
RegionFit fit_region(const Features& input, const Cut& cut, int hole, const Features& target, const Patch& patch,
                     int ring, double scale, const RegionFitOptions& options = {});

// Weighted rigid fit with a fixed uniform scale: the rotation and translation minimizing
// sum w_i |scale * R * src_i + t - dst_i|^2 (Kabsch with weights; Eigen's umeyama has none).
Similarity weighted_rigid(const std::vector<Vec3>& src, const std::vector<Vec3>& dst, const std::vector<double>& weight,
                          double scale);

}  // namespace graft::transfer
