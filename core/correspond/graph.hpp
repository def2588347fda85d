#pragma once
// The input graph of the correspondence network and its local topology (Lian et al. 2022,
// "Topology Constrained Shape Correspondence", TC-NET, Sec. 3.2 and 4): each vertex's k nearest
// vertices and the LLE weights that reconstruct it from them (Roweis and Saul 2000, "Nonlinear
// dimensionality reduction by locally linear embedding").
#include <array>
#include <vector>

#include "core/mesh/adjacency.hpp"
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
// The same on any graph: `adjacency` rows are each node's neighbours, edge lengths the distances
// between `points`.
Neighbourhoods nearest_along_graph(const Csr& adjacency, const std::vector<Vec3>& points, int k);

// One coarsening step of the multi-scale network (FeaStNet's pooling, after Dhillon et al. 2007,
// "Weighted graph cuts without eigenvectors", Graclus): nodes visited in index order, each
// unmatched node paired with the unmatched neighbour that maximizes the normalized cut
// w_ij (1/d_i + 1/d_j), w_ij = exp(-(|x_i - x_j| / mean edge length)^2), d_i = sum_j w_ij; a node
// with no unmatched neighbour stays alone. Deterministic, and the same for meshes that share a
// connectivity and nearly the same edge lengths, so a pose does not change the hierarchy much.
struct CoarseLevel {
  int nodes = 0;                            // clusters
  std::vector<std::array<int, 2>> members;  // per cluster, its finer nodes (a singleton twice)
  std::vector<int> parent;                  // per finer node, its cluster
  std::vector<Vec3> points;                 // per cluster, its members' mean
  Csr adjacency;                            // clusters joined by a finer edge
};
CoarseLevel graclus_coarsen(const Csr& adjacency, const std::vector<Vec3>& points);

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
