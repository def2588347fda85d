#pragma once
// The dual graph of a triangle surface: one node per face, one arc per interior edge shared by
// two faces, with what the labeling energy (van Kaick et al. 2011, Eq. 3) weighs an arc by.
#include <array>
#include <vector>

#include "core/mesh/surface.hpp"

namespace graft::label {

struct FaceGraph {
  std::vector<std::array<int, 2>> arcs;    // the two faces of each interior manifold edge
  std::vector<double> length;              // that edge's length, mesh units
  std::vector<double> angle;               // angle between the two face normals, radians, in [0, pi]
  std::vector<bool> concave;               // true when the edge folds inward (a crease between parts)
  std::vector<std::vector<int>> adjacent;  // face -> neighbouring faces
  std::vector<Vec3> centroid, normal;      // per face
  std::vector<double> area;                // per face
  double total_area = 0.0;
};

FaceGraph face_graph(const Surface& surface);

// What cutting the surface along an edge costs, per unit of length: full along convex or flat
// edges, falling off quickly with the fold angle along concave ones (parts meet at concave
// creases: the minima rule of Hoffman and Richards 1984, "Parts of recognition").
double crease_weight(double angle, bool concave);

}  // namespace graft::label
