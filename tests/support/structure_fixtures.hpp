#pragma once
// Closed shapes whose Reeb graphs are known: stars of capsule arms (a capsule is a star of two
// opposite arms), built as the zero set of a signed distance by marching tetrahedra.
#include <vector>

#include "core/mesh/mesh.hpp"
#include "core/mesh/surface.hpp"

namespace graft::test {

// The union of capsules from the origin to each tip, radius `radius`; grid spacing `spacing`.
Surface capsule_star(const std::vector<Vec3>& tips, double radius, double spacing = 0.06);
// Arms along +-x (and +-y for four): the capsule and the plus-shaped star.
Surface capsule(double half_length = 1.0, double radius = 0.3, double spacing = 0.06);
Surface plus_star(double arm = 1.0, double radius = 0.25, double spacing = 0.06);

// A four-armed star whose arm lengths and directions `variant` perturbs, labeled "body" (within
// 0.45 of the centre), "arm" and "hand" (the outer quarter of each arm's length).
struct LabeledSurface {
  Surface surface;
  Labels labels;
};
LabeledSurface labeled_star(int variant, double spacing = 0.07);

}  // namespace graft::test
