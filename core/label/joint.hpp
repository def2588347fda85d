#pragma once
// Joint labeling of two meshes (van Kaick et al. 2011, Sec. 5): the graph of both meshes' faces,
// linked by the inter-mesh arcs of the learned feature pairing (assignment.hpp), labeled at once by
// alpha-beta swap with the energy of Eq. 1: each mesh's unary and intra-mesh terms (Eq. 2-3) and
// B_inter = L(l_i, l_j) nu sigma_ij / |arcs| (Eq. 4; dividing by the arc count keeps nu independent
// of the meshes' resolution, as the area and sqrt(area) factors do for Eq. 2-3). Faces that end up
// with the same label on both meshes are corresponding parts.
#include "core/label/assignment.hpp"
#include "core/label/model.hpp"

namespace graft::label {

struct JointOptions {
  double nu = -1.0;  // weight of the inter-mesh term; < 0: the model's (grid-searched) nu
};

struct JointResult {
  LabelResult a, b;
  int inter_arcs = 0;
  double nu = 0.0;
};

// Classifiers, single-mesh graph cuts, feature pairing and the joint graph cut. Throws InputError
// when the model has no assignment classifier.
JointResult label_pair(const Model& model, const PreparedMesh& a, const PreparedMesh& b,
                       const JointOptions& options = {});

// The joint graph cut alone, from the single-mesh results `ra`, `rb` (their probabilities and
// graph-cut labels, the starting labeling) and the inter-mesh arcs. With nu <= 0 or no arcs the
// result is `ra`, `rb` unchanged.
JointResult joint_labeling(const Model& model, const PreparedMesh& a, const LabelResult& ra, const PreparedMesh& b,
                           const LabelResult& rb, const std::vector<InterArc>& arcs, const EnergyParams& params);

}  // namespace graft::label
