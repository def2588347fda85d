#pragma once
// The input graph of the correspondence network and its local topology (Lian et al. 2022,
// "Topology Constrained Shape Correspondence", TC-NET, Sec. 3.2 and 4): each vertex's k nearest
// vertices and the LLE weights that reconstruct it from them (Roweis and Saul 2000, "Nonlinear
// dimensionality reduction by locally linear embedding").
#include <vector>

#include "core/mesh/surface.hpp"

namespace graft::correspond {

// Fixed-degree neighbourhoods, row-major: rows x k vertex indices.
struct Neighbourhoods {
  int rows = 0;
  int k = 0;
  std::vector<int> index;  // rows * k
  const int* row(int r) const { return index.data() + static_cast<std::size_t>(r) * k; }
};

// The k vertices nearest to each vertex along the mesh's edges (Dijkstra, edge lengths), the
// vertex itself excluded. The paper takes the 6 nearest points in space; along the surface, two
// limbs that touch (a hand on a thigh) are not neighbours, and the graph does not change with the
// pose. A component with fewer than k + 1 vertices repeats its farthest vertex (or the vertex
// itself when alone).
Neighbourhoods nearest_along_surface(const Surface& surface, int k);

// LLE reconstruction weights of each vertex from its neighbours (Eq. 1-2 of TC-NET): minimize
// |x_i - sum_j w_ij x_j|^2 subject to sum_j w_ij = 1, with the local Gram matrix regularized by
// `regularization` times its trace (Roweis and Saul's fix for k > dimension, where the Gram matrix
// is singular). rows * k weights, each row summing to 1.
std::vector<float> lle_weights(const std::vector<Vec3>& points, const Neighbourhoods& nbrs,
                               double regularization = 1e-3);

// Total surface area.
double surface_area(const Surface& surface);

// Shortest distances along edges from `sources` (each at distance 0) to every vertex, and the
// source each vertex is nearest to (-1 where unreachable).
void edge_dijkstra(const Surface& surface, const std::vector<int>& sources, std::vector<double>& distance,
                   std::vector<int>* nearest_source = nullptr);

}  // namespace graft::correspond
