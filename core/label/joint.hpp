#pragma once
// Joint labeling of two meshes (seed 000, Sec. 5): the graph of both meshes' faces, linked by
// inter-mesh arcs between faces with similar descriptors (the term of Eq. 4), labeled at once by
// alpha-beta swap. Faces that end up with the same label on both meshes are corresponding parts.
//
// Simplification (documented in docs/LABELING.md): the paper learns a classifier of candidate
// assignments and picks nu by grid search; here the confidence sigma_ij is the similarity
// exp(-d^2 / median d^2) of standardized descriptors, and nu is an option.
#include "core/label/model.hpp"

namespace graft::label {

struct JointOptions {
  int candidates = 10;     // nearest faces of B per face of A (seed 000: k = 10)
  double keep = 0.2;       // fraction of candidate assignments kept, the most similar (20 %)
  double nu = 0.5;         // total weight of the inter-mesh term, shared by the kept arcs
  int max_faces = 3000;    // faces of each mesh considered for pairing (evenly subsampled)
};

struct JointResult {
  LabelResult a, b;
  int inter_arcs = 0;
};

JointResult label_pair(const Model& model, const PreparedMesh& a, const PreparedMesh& b,
                       const JointOptions& options = {});

}  // namespace graft::label
