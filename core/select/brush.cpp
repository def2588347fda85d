#include "core/select/brush.hpp"

#include <algorithm>
#include <iterator>

#include "core/util/error.hpp"

namespace graft::select {

Vec3 position(const Mesh& mesh, const SurfacePoint& p) {
  const TriMesh& tri = mesh.tri();
  Vec3 out = Vec3::Zero();
  int k = 0;
  for (auto vh : tri.fv_range(TriMesh::FaceHandle(p.face))) {
    const auto& q = tri.point(vh);
    out += p.bary[k++] * Vec3(q[0], q[1], q[2]);
  }
  return out;
}

std::vector<int> brush_disk(const Mesh& mesh, const SurfacePoint& center, double radius) {
  const TriMesh& tri = mesh.tri();
  if (center.face < 0 || center.face >= mesh.num_faces()) {
    throw InputError("brush: face " + std::to_string(center.face) + " does not exist (the mesh has " +
                     std::to_string(mesh.num_faces()) + " faces)");
  }
  const Vec3 c = position(mesh, center);
  const double r2 = radius * radius;
  auto inside = [&](TriMesh::VertexHandle vh) {
    const auto& q = tri.point(vh);
    return (Vec3(q[0], q[1], q[2]) - c).squaredNorm() < r2;
  };
  std::vector<char> seen(tri.n_vertices(), 0);
  std::vector<int> out, stack;
  for (auto vh : tri.fv_range(TriMesh::FaceHandle(center.face))) {
    seen[vh.idx()] = 1;
    if (inside(vh)) stack.push_back(vh.idx());
  }
  // A radius smaller than the face: paint its nearest corner so that a click always paints.
  if (stack.empty()) {
    int best = 0;
    for (int k = 1; k < 3; ++k)
      if (center.bary[k] > center.bary[best]) best = k;
    int k = 0;
    for (auto vh : tri.fv_range(TriMesh::FaceHandle(center.face)))
      if (k++ == best) stack.push_back(vh.idx());
  }
  while (!stack.empty()) {
    const int v = stack.back();
    stack.pop_back();
    out.push_back(v);
    for (auto nh : tri.vv_range(TriMesh::VertexHandle(v))) {
      if (seen[nh.idx()]) continue;
      seen[nh.idx()] = 1;
      if (inside(nh)) stack.push_back(nh.idx());
    }
  }
  std::sort(out.begin(), out.end());
  return out;
}

Selection::Selection(std::vector<int> vertices) : vertices_(std::move(vertices)) {
  std::sort(vertices_.begin(), vertices_.end());
  vertices_.erase(std::unique(vertices_.begin(), vertices_.end()), vertices_.end());
}

void Selection::add(const std::vector<int>& vertices) {
  std::vector<int> sorted(vertices);
  std::sort(sorted.begin(), sorted.end());
  std::vector<int> merged;
  std::set_union(vertices_.begin(), vertices_.end(), sorted.begin(), sorted.end(), std::back_inserter(merged));
  vertices_ = std::move(merged);
}

void Selection::erase(const std::vector<int>& vertices) {
  std::vector<int> sorted(vertices);
  std::sort(sorted.begin(), sorted.end());
  std::vector<int> kept;
  std::set_difference(vertices_.begin(), vertices_.end(), sorted.begin(), sorted.end(), std::back_inserter(kept));
  vertices_ = std::move(kept);
}

bool Selection::contains(int v) const { return std::binary_search(vertices_.begin(), vertices_.end(), v); }

}  // namespace graft::select
