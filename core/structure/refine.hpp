#pragma once
// Label borders moved onto the creases near them. A labeling carried over by the structural
// matching has the borders of the Reeb graph's patches: level sets of the function, which cross
// a limb where the function says, not where the part ends. Parts meet at concave creases (the
// minima rule), so each border is let move, a bounded distance, to where cutting the surface is
// cheap: the labeling is the minimum of an energy whose data term charges any label other than
// the carried one by area, and whose smoothness term charges a border by its length times the
// crease weight of its edges (core/label/face_graph.hpp), minimized by alpha-beta swap graph cuts
// (core/label/graph_cut.hpp).
#include "core/mesh/mesh.hpp"

namespace graft::structure {

struct RefineOptions {
  // How far a border may move to a crease, as a share of sqrt(mesh area): a face takes another
  // label when that saves cut cost; relabeling costs area / (reach sqrt(area)), so a border of
  // length L moves a distance d only if that saves more than L d / (reach sqrt(area)).
  // 0.1 chosen on the development meshes (PSB 1-5 of seven categories; docs/STRUCTURE.md);
  // 0 leaves the borders as they are.
  double reach = 0.1;
  int sweeps = 3;  // alpha-beta swap sweeps at most
  // Before the borders move: with an oriented matching (Matching::oriented), each source face
  // takes the label of the nearest face of its node's target patch, the face carried by the
  // matching's orientation about its node's centroid onto the target node's centroid, instead of
  // the patch's majority label. A band across the body then keeps its chest and its back apart.
  // Chosen on the development meshes (docs/STRUCTURE.md).
  bool nearest = true;
  // With the nearest faces: each source node looks in the patch of its cheapest target node
  // under the orientation (Matching::cheapest), not only the node the one-to-one matching gave
  // it. Chosen on the development meshes (docs/STRUCTURE.md).
  bool cheapest = true;
};

// `labels` on `mesh`'s faces (every face labeled); the same names, the borders moved. A labeling
// of one label, or of a mesh without interior edges, comes back as it was.
Labels refine_borders(const Mesh& mesh, const Labels& labels, const RefineOptions& options = {});

}  // namespace graft::structure
