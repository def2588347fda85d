#pragma once
// A triangle surface as plain arrays: the form geometry solvers (geodesics, CGAL adapters,
// renderers) consume. The editable Mesh (core/mesh/mesh.hpp) converts to it.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <vector>

namespace graft {

using Vec3 = Eigen::Vector3d;
using Tri = std::array<int, 3>;

struct Surface {
  std::vector<Vec3> vertices;  // positions, in mesh units
  std::vector<Tri> faces;      // 0-based vertex indices, counter-clockwise seen from outside

  int num_vertices() const { return static_cast<int>(vertices.size()); }
  int num_faces() const { return static_cast<int>(faces.size()); }
};

}  // namespace graft
