#pragma once
// The brush: a disk on the surface around a picked point, added to or erased from a selection.
#include <vector>

#include "core/mesh/mesh.hpp"

namespace graft::select {

// A point on the surface: a face and barycentric weights of its three corners.
struct SurfacePoint {
  int face = -1;
  Vec3 bary{1.0 / 3, 1.0 / 3, 1.0 / 3};
};

Vec3 position(const Mesh& mesh, const SurfacePoint& p);

// The vertices of the disk of `radius` (mesh units) around `center`: the vertices closer than
// `radius` in space that are reached from the center's face through such vertices. Growing
// through mesh edges keeps the disk on the surface (it never jumps to a nearby finger); using
// the straight distance inside it makes the rim round whatever the triangulation, where an
// edge-graph distance would be a polygon biased by edge directions. For brush radii (small
// against the curvature radius) it is the geodesic disk to within the chord error.
std::vector<int> brush_disk(const Mesh& mesh, const SurfacePoint& center, double radius);

// A vertex set being painted: sorted, unique.
class Selection {
 public:
  Selection() = default;
  explicit Selection(std::vector<int> vertices);

  void add(const std::vector<int>& vertices);
  void erase(const std::vector<int>& vertices);
  void clear() { vertices_.clear(); }
  bool empty() const { return vertices_.empty(); }
  int size() const { return static_cast<int>(vertices_.size()); }
  const std::vector<int>& vertices() const { return vertices_; }
  bool contains(int v) const;

 private:
  std::vector<int> vertices_;
};

}  // namespace graft::select
