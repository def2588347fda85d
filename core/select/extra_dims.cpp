#include "core/select/extra_dims.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <vector>

#include "core/label/face_graph.hpp"
#include "core/label/features.hpp"
#include "core/mesh/topology.hpp"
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

Eigen::MatrixXd second_part_columns(const Mesh& mesh, const std::vector<std::string>& label_space) {
  const int n = mesh.num_vertices();
  const double inf = std::numeric_limits<double>::infinity();
  Eigen::MatrixXd out = Eigen::MatrixXd::Constant(n, static_cast<long>(label_space.size()), inf);
  if (!mesh.has_labels()) return out;
  const TriMesh& tri = mesh.tri();
  std::vector<std::string> key_of_label;
  for (const auto& name : mesh.label_names()) key_of_label.push_back(label_key(name));
  std::map<std::string, std::vector<int>> vertices_of_key;
  for (auto fh : tri.faces()) {
    const int l = mesh.face_label(fh.idx());
    if (l < 0) continue;
    for (auto vh : tri.fv_range(fh)) vertices_of_key[key_of_label[static_cast<std::size_t>(l)]].push_back(vh.idx());
  }
  for (auto& entry : vertices_of_key) {
    const auto it = std::lower_bound(label_space.begin(), label_space.end(), entry.first);
    if (it == label_space.end() || *it != entry.first) continue;
    std::vector<int>& verts = entry.second;
    std::sort(verts.begin(), verts.end());
    verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
    std::vector<std::vector<int>> parts;
    for (auto& part : connected_regions(mesh, verts)) {
      // Stray faces of a label (labeling noise) are no part.
      if (static_cast<double>(part.size()) >= kSecondPartShare * static_cast<double>(verts.size()))
        parts.push_back(std::move(part));
    }
    if (parts.size() < 2) continue;
    std::vector<double> first(static_cast<std::size_t>(n), inf), second(static_cast<std::size_t>(n), inf);
    for (const auto& part : parts) {
      const std::vector<double> d = edge_distances(mesh, part);
      for (int v = 0; v < n; ++v) {
        const double x = d[static_cast<std::size_t>(v)];
        if (x < first[static_cast<std::size_t>(v)]) {
          second[static_cast<std::size_t>(v)] = first[static_cast<std::size_t>(v)];
          first[static_cast<std::size_t>(v)] = x;
        } else if (x < second[static_cast<std::size_t>(v)]) {
          second[static_cast<std::size_t>(v)] = x;
        }
      }
    }
    const long c = it - label_space.begin();
    for (int v = 0; v < n; ++v) out(v, c) = second[static_cast<std::size_t>(v)];
  }
  extra_normalize_by_max(out);
  return out;
}

}  // namespace graft::select
