#pragma once
// Label-free dimensions the retrieval evaluation can put beside the label distances
// (QueryIndex::Extra; docs/RETRIEVAL.md says what each scored). Experiments: not cached or stored.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/mesh/mesh.hpp"

namespace graft::select {

// Sources of the approximate average geodesic distance: farthest-point samples along mesh edges.
inline constexpr int kAgdSources = 16;

// n x 1: the mean edge distance to kAgdSources farthest-point samples (the first one the vertex
// farthest from vertex 0), over its largest value on the mesh: an approximation of the average
// geodesic distance (Hilaga et al. 2001, "Topology matching for fully automatic similarity
// estimation of 3D shapes"), low in the middle of the body, 1 at the farthest tip.
Eigen::MatrixXd agd_column(const Mesh& mesh);

// n x 2 from the mesh's reflective symmetry plane (label::reflective_symmetry, the one the
// labeling features use): each vertex's distance to the plane over the largest one, and
// |normal . plane normal| (0 on the chest and the back, 1 on the flanks). Zero columns when no
// plane mirrors half the surface (cost >= 0.5, as for the labeling features).
Eigen::MatrixXd mirror_columns(const Mesh& mesh);

// n x 1: the edge distance to the midline (the vertices of the edges the symmetry plane crosses),
// over its largest value: intrinsic once the midline is found. Zero when there is no plane.
Eigen::MatrixXd midline_column(const Mesh& mesh);

// n x labels: for each label of `label_space` (sorted label keys) with two or more parts on the
// mesh (connected pieces of its faces, each at least kSecondPartShare of the label's vertices),
// the edge distance to its second-nearest part over the largest one on the mesh; +inf (absent)
// for a label with fewer parts. The nearest part's distance is the label distance itself; the
// second one tells the inner side of a leg (near the other leg) from the outer one, and the
// middle of the chest (as near one arm as the other) from its sides, and it is mirror-invariant.
inline constexpr double kSecondPartShare = 0.05;
Eigen::MatrixXd second_part_columns(const Mesh& mesh, const std::vector<std::string>& label_space);

}  // namespace graft::select
