#pragma once
// Neighborhoods and measures on a Mesh: vertex areas, k-rings, components, boundary loops.
#include <vector>

#include "core/mesh/mesh.hpp"

namespace graft {

// A third of the incident faces' areas, per vertex (the area weight of METHOD §5).
std::vector<double> vertex_areas(const Mesh& mesh);
double surface_area(const Mesh& mesh);

// Vertices within k edges of the seed set, the seeds excluded (the ring), ascending.
std::vector<int> k_ring(const Mesh& mesh, const std::vector<int>& seeds, int k);

// Component id per vertex (0..count-1, numbered by smallest vertex) and the count.
struct Components {
  std::vector<int> of_vertex;
  int count = 0;
};
Components connected_components(const Mesh& mesh);
// Components of the sub-graph induced by `vertices` (edges between two of them), each a sorted
// vertex list.
std::vector<std::vector<int>> connected_regions(const Mesh& mesh, const std::vector<int>& vertices);

// Each boundary loop as a cyclic vertex list.
std::vector<std::vector<int>> boundary_loops(const Mesh& mesh);

// Mean edge length and the bounding-box diagonal: scales for defaults in mesh units.
double mean_edge_length(const Mesh& mesh);
double bounding_diagonal(const Mesh& mesh);

}  // namespace graft
