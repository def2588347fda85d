#include "core/semantic/placement_frame.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/mesh/mesh.hpp"
#include "core/mesh/topology.hpp"

namespace graft::semantic {

namespace {

// A part holds at least this share of its label's area (a stray face or two is no hand).
constexpr double kPlacementFramePartShare = 0.1;

int placement_frame_find(std::vector<int>& parent, int v) {
  while (parent[static_cast<std::size_t>(v)] != v) {
    parent[static_cast<std::size_t>(v)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(v)])];
    v = parent[static_cast<std::size_t>(v)];
  }
  return v;
}

}  // namespace

PlacementFrame placement_frame(const Mesh& mesh, const Eigen::MatrixXd& descriptor, int labels,
                               Eigen::MatrixX3d* normalized) {
  const TriMesh& tri = mesh.tri();
  const int n = mesh.num_vertices();
  const std::vector<double> area = vertex_areas(mesh);
  double total = 0.0;
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  for (auto vh : tri.vertices()) {
    const auto& p = tri.point(vh);
    const double a = area[static_cast<std::size_t>(vh.idx())];
    total += a;
    center += a * Eigen::Vector3d(p[0], p[1], p[2]);
  }
  center /= std::max(total, 1e-300);
  const double scale = 1.0 / std::sqrt(std::max(total, 1e-300));
  Eigen::MatrixX3d x(n, 3);
  for (auto vh : tri.vertices()) {
    const auto& p = tri.point(vh);
    x.row(vh.idx()) = ((Eigen::Vector3d(p[0], p[1], p[2]) - center) * scale).transpose();
  }
  PlacementFrame frame;
  const int cols = std::min<int>(labels, static_cast<int>(descriptor.cols()));
  frame.label.assign(static_cast<std::size_t>(std::max(labels, 0)), PlacedPart{});
  frame.parts.assign(static_cast<std::size_t>(std::max(labels, 0)), {});
  std::vector<int> parent(static_cast<std::size_t>(n));
  struct Face {
    int corner[3];
    double area;
    Eigen::Vector3d centroid;
  };
  std::vector<Face> faces;
  faces.reserve(static_cast<std::size_t>(mesh.num_faces()));
  for (auto fh : tri.faces()) {
    Face f{};
    int k = 0;
    for (auto vh : tri.fv_range(fh)) f.corner[k++] = vh.idx();
    f.area = tri.calc_face_area(fh) * scale * scale;
    f.centroid = (x.row(f.corner[0]) + x.row(f.corner[1]) + x.row(f.corner[2])).transpose() / 3.0;
    faces.push_back(f);
  }
  std::vector<PlacedPart> sums(static_cast<std::size_t>(n));
  for (int l = 0; l < cols; ++l) {
    std::iota(parent.begin(), parent.end(), 0);
    PlacedPart whole;
    std::vector<int> used;
    for (const Face& f : faces) {
      if (descriptor(f.corner[0], l) > 0.0 || descriptor(f.corner[1], l) > 0.0 || descriptor(f.corner[2], l) > 0.0)
        continue;
      whole.area += f.area;
      whole.centroid += f.area * f.centroid;
      for (int c = 1; c < 3; ++c) {
        const int a = placement_frame_find(parent, f.corner[0]), b = placement_frame_find(parent, f.corner[c]);
        if (a != b) parent[static_cast<std::size_t>(a)] = b;
      }
    }
    if (!(whole.area > 0.0)) continue;
    whole.centroid /= whole.area;
    frame.label[static_cast<std::size_t>(l)] = whole;
    for (const Face& f : faces) {
      if (descriptor(f.corner[0], l) > 0.0 || descriptor(f.corner[1], l) > 0.0 || descriptor(f.corner[2], l) > 0.0)
        continue;
      PlacedPart& s = sums[static_cast<std::size_t>(placement_frame_find(parent, f.corner[0]))];
      if (s.area == 0.0) used.push_back(placement_frame_find(parent, f.corner[0]));
      s.area += f.area;
      s.centroid += f.area * f.centroid;
    }
    auto& parts = frame.parts[static_cast<std::size_t>(l)];
    for (int r : used) {
      PlacedPart& s = sums[static_cast<std::size_t>(r)];
      if (s.area >= kPlacementFramePartShare * whole.area) parts.push_back({s.centroid / s.area, s.area});
      s = PlacedPart{};
    }
    std::sort(parts.begin(), parts.end(), [](const PlacedPart& a, const PlacedPart& b) { return a.area > b.area; });
  }
  if (normalized) *normalized = std::move(x);
  return frame;
}

}  // namespace graft::semantic
