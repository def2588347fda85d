// Per-vertex features for matching (position, normal, curvature, descriptor) and the match cost of Eq. 8.
#include "core/transfer/align.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <queue>
#include <string>

#include "core/mesh/topology.hpp"
#include "core/transfer/detail.hpp"
#include "core/util/error.hpp"

namespace graft::transfer {

Features compute_features(const Mesh& mesh, const Eigen::MatrixXd& descriptor) {
  const TriMesh& tri = mesh.tri();
  const int n = mesh.num_vertices();
  if (descriptor.rows() != n) {
    throw InputError(mesh.origin + ": descriptor has " + std::to_string(descriptor.rows()) + " rows for " +
                     std::to_string(n) + " vertices");
  }
  Features f;
  f.descriptor = &descriptor;
  f.position.resize(n);
  f.normal.assign(n, Vec3::Zero());
  f.curvature.assign(n, 0.0);
  for (int v = 0; v < n; ++v) f.position[v] = detail::point(tri, v);
  std::vector<double> angle(n, 0.0), area(n, 0.0);
  for (auto fh : tri.faces()) {
    int idx[3];
    int k = 0;
    for (auto vh : tri.fv_range(fh)) idx[k++] = vh.idx();
    const Vec3 cross = (f.position[idx[1]] - f.position[idx[0]]).cross(f.position[idx[2]] - f.position[idx[0]]);
    for (int j = 0; j < 3; ++j) {
      const int v = idx[j];
      f.normal[v] += cross;  // |cross| = twice the area: area weighting
      area[v] += cross.norm() / 6.0;
      const Vec3 a = f.position[idx[(j + 1) % 3]] - f.position[v];
      const Vec3 b = f.position[idx[(j + 2) % 3]] - f.position[v];
      angle[v] += std::atan2(a.cross(b).norm(), a.dot(b));
    }
  }
  for (int v = 0; v < n; ++v) {
    const double len = f.normal[v].norm();
    if (len > 0) f.normal[v] /= len;
    const double full = tri.is_boundary(TriMesh::VertexHandle(v)) ? M_PI : 2.0 * M_PI;
    f.curvature[v] = area[v] > 0 ? (full - angle[v]) / area[v] : 0.0;
  }
  return f;
}

double descriptor_distance(const Eigen::MatrixXd& a, int ra, const Eigen::MatrixXd& b, int rb) {
  double sum = 0.0;
  for (Eigen::Index c = 0; c < a.cols(); ++c) {
    const double x = a(ra, c), y = b(rb, c);
    if (std::isfinite(x) && std::isfinite(y)) sum += (x - y) * (x - y);
  }
  return std::sqrt(sum);
}

double match_cost(const MatchWeights& w, double radius, const Features& fa, int a, const Vec3& pa, const Vec3& na,
                  const Features& fb, int b, const Vec3& pb, const Vec3& nb) {
  double cost = 0.0;
  if (w.position != 0) cost += w.position * (pa - pb).norm() / radius;
  if (w.normal != 0) cost += w.normal * std::acos(std::clamp(na.dot(nb), -1.0, 1.0)) / M_PI;
  if (w.curvature != 0) cost += w.curvature * std::abs(fa.curvature[a] - fb.curvature[b]) * radius * radius;
  if (w.semantic != 0) cost += w.semantic * descriptor_distance(*fa.descriptor, a, *fb.descriptor, b);
  return cost;
}

}  // namespace graft::transfer
