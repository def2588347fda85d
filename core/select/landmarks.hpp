#pragma once
// Landmarks found on a labeled mesh from its labels and its geometry alone, named the same way on
// every mesh of a category, for the sub-part retrieval benchmark on real meshes (METHOD §5;
// docs/RETRIEVAL.md, protocol `landmarks`).
#include <string>
#include <vector>

#include "core/mesh/mesh.hpp"

namespace graft::select {

// One landmark: a name that means the same place on every mesh of a category, and each of its
// occurrences on this mesh (both hands, four legs: labels do not tell left from right, so the
// occurrences are each other's mirror partners).
struct Landmark {
  std::string name;
  std::vector<int> vertices;  // one vertex per occurrence
};

// For every connected part of every label (label names compared by label_key):
// - a part with one border loop (a hand, a head, a tail): `tip:L`, its vertex farthest from the
//   loop along the surface; `loop:L>M`, where the shortest path from the tip meets the loop to
//   label M; `along:L:1/3` and `along:L:2/3`, the points of that path at a third and two thirds
//   of its length from the loop (inside the part, away from every border);
// - a part with two border loops (a forearm between hand and upper arm): the shortest path
//   between the loops; `loop:L>M` at each end and `along:L:1/2` at its middle.
// Parts with no border or with three or more (a torso) give none: no place on them is named by
// the labels alone (the chest and the back are alike to them). Distances are along mesh edges.
std::vector<Landmark> find_landmarks(const Mesh& mesh);

// Vertices reached first from `sources` along mesh edges until their area (a third of the
// incident faces) reaches `area`: a geodesic disk of a given area around a point, or around
// several points at once (each grows to `area` on its own when `each` is true).
std::vector<int> grow_by_area(const Mesh& mesh, const std::vector<double>& vertex_area, const std::vector<int>& sources,
                              double area, bool each);

// Distances along mesh edges from the set `sources` to every vertex (+inf where unreachable).
std::vector<double> edge_distances(const Mesh& mesh, const std::vector<int>& sources);

}  // namespace graft::select
