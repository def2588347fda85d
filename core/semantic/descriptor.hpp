#pragma once
// The semantic descriptor of Léon et al. 2016 ("Semantic correspondence across 3D models for
// example-based modeling", Sec. 4; METHOD §1): for every vertex v and every label l of a mesh,
// d_l(v) = geodesic distance from v to the nearest vertex of the faces labeled l. One multi-source
// geodesic solve per label; the labels run in parallel.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "core/geodesic/geodesic.hpp"
#include "core/mesh/mesh.hpp"

namespace graft::semantic {

// How descriptors are scaled before they are compared across meshes (METHOD §1).
enum class Normalization {
  None,         // raw geodesic distances in mesh units
  MaxPerLabel,  // each dimension divided by that mesh's largest finite value (the author's code)
  SqrtArea,     // every dimension divided by sqrt(surface area): scale-invariant, shape-faithful
};
// The default, chosen by the retrieval evaluation (docs/RETRIEVAL.md).
inline constexpr Normalization kDefaultNormalization = Normalization::MaxPerLabel;

const char* to_string(Normalization n);
Normalization parse_normalization(const std::string& name);  // "none" "max" "area"; throws

struct DescriptorOptions {
  geodesic::Method method = geodesic::Method::Exact;  // exact window propagation, or heat
};

struct Descriptor {
  std::vector<std::string> labels;  // one name per dimension (the mesh's own spelling)
  Eigen::MatrixXd distance;         // vertices x labels, raw distances; +inf where unreachable
  double area = 0.0;                // surface area of the mesh, for SqrtArea

  int num_vertices() const { return static_cast<int>(distance.rows()); }
  int num_labels() const { return static_cast<int>(distance.cols()); }
  // The matrix scaled by `n` (infinite entries stay infinite).
  Eigen::MatrixXd normalized(Normalization n) const;
  // The per-dimension divisor that `normalized` applies.
  Eigen::VectorXd scale(Normalization n) const;
};

// Computes the descriptor of a labeled mesh. Throws InputError if the mesh has no labels.
// A label with no face gives an all-infinite dimension.
Descriptor compute_descriptor(const Mesh& mesh, const DescriptorOptions& options = {});

}  // namespace graft::semantic
