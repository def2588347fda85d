#pragma once
// The soft ICP of the fusion (Léon et al. 2016, Sec. 6.2, after SnapPaste, Sharf et al. 2006): the
// two sides of one seam, and the iterations that move them alternately onto each other by partial
// rigid transforms whose weight decays with the distance from the seam. Not part of the room's
// interface.
#include <vector>

#include "core/transfer/align.hpp"
#include "core/transfer/detail.hpp"

namespace graft::transfer::detail {

// The side of one seam: a part's vertices, its loop, distances from it, and what Eq. 8 needs.
struct SnapSide {
  std::vector<Vec3>* pos = nullptr;  // positions being moved (shared with the output)
  std::vector<Vec3> normal;          // per vertex, in input coordinates
  std::vector<int> feature;          // per vertex, index into the Features of its mesh
  const Features* features = nullptr;
  std::vector<int> loop;     // seam loop (vertex indices of this side)
  std::vector<double> dist;  // edge distance from the loop, input units
  std::vector<int> nearest;  // nearest loop position (-1: outside this seam's reach)
  std::vector<int> band;     // vertices that take part in the snapping
  std::vector<int> overlap;  // vertices past the seam that overlay the other part
  std::vector<char> is_overlap;
};

// The soft ICP over one seam: `iterations` steps, the patch side moving first, each half-way (all
// the way on the last), with a support that shrinks from `width` by (1 - elasticity) per step
// down to `edge`. `window`: seam vertices per local transform, 0 for the mover's loop / 12.
// `radius`: the hole loop's mean radius (Eq. 8's unit).
void soft_icp(SnapSide& patch, SnapSide& kept, const MatchWeights& weights, int iterations, double elasticity,
              int window, double width, double edge, double radius);

// Largest distance from a vertex of one loop to the polyline of the other, both ways.
double loop_gap(const std::vector<Vec3>& a, const std::vector<Vec3>& b);

// edge_dijkstra on the kept part of a cut, in kept vertex indices, without building it: the kept
// edges of the input, visited in the order the kept mesh's circulators would give (around a
// hole's loop vertex, from its boundary halfedge on).
void kept_dijkstra(const Cut& cut, const KeptNumbering& kn, const std::vector<int>& sources, std::vector<double>& dist,
                   std::vector<int>& nearest, double limit);

}  // namespace graft::transfer::detail
