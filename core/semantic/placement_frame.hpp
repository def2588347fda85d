#pragma once
// A mesh's label frame for the placement prior of sized answers (core/select/placement.hpp,
// docs/RETRIEVAL.md): where each label and its main connected parts sit on the mesh, in
// normalized coordinates. Computed here, from the mesh and its label distances, so that the
// database store (core/semantic/store.hpp) keeps it beside the descriptor and its answers equal
// the in-memory query's.
#include <Eigen/Core>
#include <vector>

namespace graft {
class Mesh;
}

namespace graft::semantic {

struct PlacedPart {
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();  // normalized coordinates (placement_frame)
  double area = 0.0;                                   // over the mesh's area
};

// One mesh's labels in normalized coordinates (minus the mesh's area centroid, over the square
// root of its area), per label-space column: the label's faces (d_l = 0 at their three corners)
// as a whole, and their connected parts that hold a tenth of the label's area or more, largest
// first. A column the mesh lacks has area 0 and no parts.
struct PlacementFrame {
  std::vector<PlacedPart> label;
  std::vector<std::vector<PlacedPart>> parts;
};
// `descriptor`: the mesh's label distances in the label space (its first `labels` columns are
// read; only whether a value is 0 matters). With `normalized`, the vertices' normalized
// coordinates (n x 3) too. Each column's frame depends on that column alone, so a mesh's frame
// in its own labels, laid into a larger label space, is the frame computed in that space.
PlacementFrame placement_frame(const Mesh& mesh, const Eigen::MatrixXd& descriptor, int labels,
                               Eigen::MatrixX3d* normalized = nullptr);

}  // namespace graft::semantic
