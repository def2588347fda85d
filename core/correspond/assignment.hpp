#pragma once
// From the network's soft matching to a map onto the reference (TC-NET Sec. 3.6 and 5.2): the
// most probable reference vertex per vertex, the linear assignment of Eq. 5 on the most probable
// candidates, and the outlier refinement of Eqs. 6-7.
#include <vector>

#include "core/correspond/graph.hpp"
#include "core/mesh/surface.hpp"

namespace graft::correspond {

// The k most probable reference vertices of each vertex, most probable first (the network keeps
// only these: the whole soft matching of a 15k-vertex mesh onto a 7k-vertex reference would hold
// 10^8 numbers).
struct Candidates {
  int rows = 0;
  int k = 0;
  std::vector<int> column;  // rows * k reference vertices
  std::vector<float> prob;  // rows * k probabilities, descending per row
};

// pi_i = argmax_j B_ij.
std::vector<int> argmax_assignment(const Candidates& c);

// A sparse linear assignment problem: rows x columns, each row with its own list of allowed
// columns and costs. Minimizes the total cost over one-to-one assignments in which every row
// either takes an allowed column (no column twice) or stays unassigned at `unassigned_cost`.
struct SparseCosts {
  int rows = 0, columns = 0;
  std::vector<int> first{0};  // row r's entries are first[r] .. first[r+1]-1
  std::vector<int> column;
  std::vector<double> cost;
};
struct LapSolution {
  std::vector<int> column;  // per row, -1 when unassigned
  double cost = 0;          // the objective, unassigned rows included
  int unassigned = 0;
  int augmentations = 0;  // rows that needed a shortest augmenting path after the greedy start
};
// Exact: successive shortest augmenting paths with Dijkstra on reduced costs (the augmentation
// phase of Jonker and Volgenant 1987, "A shortest augmenting path algorithm for dense and sparse
// linear assignment problems"), started from the row minima. Written here because no Debian
// package solves a sparse rectangular LAP of this size: dlib's max_cost_assignment and the usual
// Hungarian codes are dense (a 15k x 7k matrix is 10^8 costs and O(n^3) time), LEMON's min-cost
// flow would need the bipartite graph rebuilt as a network and gives no private "unassigned"
// option. Costs must be finite; unassigned_cost must be >= 0.
LapSolution solve_sparse_lap(const SparseCosts& costs, double unassigned_cost);

// Eq. 5 on the candidates: maximize the total probability sum_i B_i,pi(i) over injective pi,
// each vertex restricted to its candidates; a vertex left out (no free candidate worth taking,
// i.e. one whose every candidate is worth less than 0, a probability off the candidate list)
// keeps its argmax. With more vertices than reference vertices, the map cannot be injective; the
// vertices without a reference vertex of their own keep their argmax too.
struct LapAssignment {
  std::vector<int> map;
  int kept_argmax = 0;
  int augmentations = 0;
};
LapAssignment lap_assignment(const Candidates& c, int reference_vertices);

// Eqs. 6-7: vertex i is an outlier when more than beta |N_i| of its neighbours j map farther than
// theta sqrt(area(Y)) from where i maps (Euclidean distance on the reference Y); each outlier
// takes the map of its nearest (along the edges of the source mesh) non-outlier. The paper's
// Eq. 7 writes the distance on Y; its text says "their nearest points", on the input: we read
// it as the input, since the outlier's own image is what is in doubt.
struct Refinement {
  std::vector<int> map;
  int outliers = 0;
};
Refinement refine_outliers(const Surface& source, const Neighbourhoods& nbrs, const std::vector<int>& map,
                           const std::vector<Vec3>& reference_points, double reference_area, double theta = 0.1,
                           double beta = 0.5);

// A map source -> reference and a map target -> reference give source -> target: each source
// vertex goes to a target vertex whose reference vertex is its own, or, where no target vertex
// maps there, to one whose reference vertex is nearest along the reference's edges.
std::vector<int> compose_through_reference(const std::vector<int>& source_to_ref, const std::vector<int>& target_to_ref,
                                           const Surface& reference);

}  // namespace graft::correspond
