#pragma once
// Per-vertex input features of the correspondence network. TC-NET feeds raw XYZ (shapes of one
// dataset share a frame); Graft's meshes come in any orientation and meshing, so the default is
// intrinsic: the geodesic distances to each labeled part (Léon et al. 2016, the label-distance
// descriptor of core/semantic), here along the edges and over sqrt(area), cheap enough for a
// 15k-vertex mesh within the pair budget. XYZ stays as the paper's ablation.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/mesh/mesh.hpp"

namespace graft::correspond {

enum class FeatureKind {
  Labels,  // distance to each of the model's labels, along the edges, over sqrt(area)
  Xyz,     // position minus the vertex mean, over sqrt(area) (the paper's input, normalized)
};
const char* to_string(FeatureKind kind);
FeatureKind parse_feature_kind(const std::string& name);  // "labels" | "xyz"; throws InputError

// vertices x dimensions (Labels: label_names.size(); Xyz: 3). For Labels the mesh must carry
// labels and at least one name of `label_names` (matched case-insensitively), else InputError
// naming the mesh; a label it lacks gets the farthest distance everywhere (with a warning).
Eigen::MatrixXf input_features(const Mesh& mesh, const Surface& surface, FeatureKind kind,
                               const std::vector<std::string>& label_names);

}  // namespace graft::correspond
