#include "core/select/extra_dims.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "core/label/face_graph.hpp"
#include "core/label/features.hpp"
#include "core/select/landmarks.hpp"

namespace graft::select {
namespace {

// Over the largest finite value (unreachable vertices keep +inf).
void extra_normalize_by_max(Eigen::MatrixXd& m) {
  for (long c = 0; c < m.cols(); ++c) {
    double top = 0.0;
    for (long v = 0; v < m.rows(); ++v) {
      if (std::isfinite(m(v, c))) top = std::max(top, m(v, c));
    }
    if (top > 0.0) m.col(c) /= top;
  }
}

}  // namespace

Eigen::MatrixXd agd_column(const Mesh& mesh) {
  const int n = mesh.num_vertices();
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(n, 1);
  if (n == 0) return out;
  std::vector<double> nearest = edge_distances(mesh, {0});
  for (int s = 0; s < kAgdSources; ++s) {
    int far = 0;
    for (int v = 0; v < n; ++v) {
      if (std::isfinite(nearest[static_cast<std::size_t>(v)]) &&
          nearest[static_cast<std::size_t>(v)] > nearest[static_cast<std::size_t>(far)])
        far = v;
    }
    const std::vector<double> d = edge_distances(mesh, {far});
    for (int v = 0; v < n; ++v) {
      out(v, 0) += d[static_cast<std::size_t>(v)];
      // The first pass measured from vertex 0, which is no sample: start afresh.
      nearest[static_cast<std::size_t>(v)] =
          s == 0 ? d[static_cast<std::size_t>(v)]
                 : std::min(nearest[static_cast<std::size_t>(v)], d[static_cast<std::size_t>(v)]);
    }
  }
  extra_normalize_by_max(out);
  return out;
}

namespace {

struct ExtraPlane {
  bool found = false;
  Vec3 normal;
  double offset = 0.0;
};

ExtraPlane extra_symmetry_plane(const Surface& s) {
  const label::FaceGraph g = label::face_graph(s);
  const label::SymmetryPlane plane = label::reflective_symmetry(s, g);
  ExtraPlane out;
  out.found = plane.cost < 0.5;
  out.normal = plane.normal;
  out.offset = plane.offset;
  return out;
}

}  // namespace

Eigen::MatrixXd mirror_columns(const Mesh& mesh) {
  const Surface s = mesh.to_surface();
  const int n = s.num_vertices();
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(n, 2);
  const ExtraPlane plane = extra_symmetry_plane(s);
  if (!plane.found) return out;
  std::vector<Vec3> normal(static_cast<std::size_t>(n), Vec3::Zero());
  for (const Tri& t : s.faces) {
    const Vec3 an = (s.vertices[t[1]] - s.vertices[t[0]]).cross(s.vertices[t[2]] - s.vertices[t[0]]);
    for (int v : t) normal[static_cast<std::size_t>(v)] += an;  // area-weighted
  }
  for (int v = 0; v < n; ++v) {
    out(v, 0) = std::abs(plane.normal.dot(s.vertices[static_cast<std::size_t>(v)]) - plane.offset);
    const double len = normal[static_cast<std::size_t>(v)].norm();
    out(v, 1) = len > 0.0 ? std::abs(plane.normal.dot(normal[static_cast<std::size_t>(v)])) / len : 0.0;
  }
  Eigen::MatrixXd first = out.leftCols(1);
  extra_normalize_by_max(first);
  out.col(0) = first.col(0);
  return out;
}

Eigen::MatrixXd midline_column(const Mesh& mesh) {
  const Surface s = mesh.to_surface();
  const int n = s.num_vertices();
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(n, 1);
  const ExtraPlane plane = extra_symmetry_plane(s);
  if (!plane.found) return out;
  std::vector<double> side(static_cast<std::size_t>(n));
  for (int v = 0; v < n; ++v)
    side[static_cast<std::size_t>(v)] = plane.normal.dot(s.vertices[static_cast<std::size_t>(v)]) - plane.offset;
  std::vector<int> midline;
  for (const Tri& t : s.faces) {
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      if ((side[static_cast<std::size_t>(a)] <= 0.0) != (side[static_cast<std::size_t>(b)] <= 0.0)) {
        // The endpoint nearer the plane stands for the crossing.
        midline.push_back(
            std::abs(side[static_cast<std::size_t>(a)]) <= std::abs(side[static_cast<std::size_t>(b)]) ? a : b);
      }
    }
  }
  std::sort(midline.begin(), midline.end());
  midline.erase(std::unique(midline.begin(), midline.end()), midline.end());
  if (midline.empty()) return out;
  const std::vector<double> d = edge_distances(mesh, midline);
  for (int v = 0; v < n; ++v) out(v, 0) = d[static_cast<std::size_t>(v)];
  extra_normalize_by_max(out);
  return out;
}

}  // namespace graft::select
