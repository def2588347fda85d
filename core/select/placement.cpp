#include "core/select/placement.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/mesh/mesh.hpp"
#include "core/mesh/topology.hpp"
#include "core/util/error.hpp"

namespace graft::select {

const char* to_string(PlacementFrom f) { return f == PlacementFrom::Mesh ? "mesh" : "part"; }

PlacementFrom parse_placement_from(const std::string& name) {
  if (name == "mesh") return PlacementFrom::Mesh;
  if (name == "part") return PlacementFrom::Part;
  throw InputError("unknown placement frame '" + name + "' (use mesh or part)");
}

namespace {

// A part holds at least this share of its label's area (a stray face or two is no hand).
constexpr double kPlacementPartShare = 0.1;

int placement_find(std::vector<int>& parent, int v) {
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
        const int a = placement_find(parent, f.corner[0]), b = placement_find(parent, f.corner[c]);
        if (a != b) parent[static_cast<std::size_t>(a)] = b;
      }
    }
    if (!(whole.area > 0.0)) continue;
    whole.centroid /= whole.area;
    frame.label[static_cast<std::size_t>(l)] = whole;
    for (const Face& f : faces) {
      if (descriptor(f.corner[0], l) > 0.0 || descriptor(f.corner[1], l) > 0.0 || descriptor(f.corner[2], l) > 0.0)
        continue;
      PlacedPart& s = sums[static_cast<std::size_t>(placement_find(parent, f.corner[0]))];
      if (s.area == 0.0) used.push_back(placement_find(parent, f.corner[0]));
      s.area += f.area;
      s.centroid += f.area * f.centroid;
    }
    auto& parts = frame.parts[static_cast<std::size_t>(l)];
    for (int r : used) {
      PlacedPart& s = sums[static_cast<std::size_t>(r)];
      if (s.area >= kPlacementPartShare * whole.area) parts.push_back({s.centroid / s.area, s.area});
      s = PlacedPart{};
    }
    std::sort(parts.begin(), parts.end(), [](const PlacedPart& a, const PlacedPart& b) { return a.area > b.area; });
  }
  if (normalized) *normalized = std::move(x);
  return frame;
}

namespace {

struct PlacementFit {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d from = Eigen::Vector3d::Zero(), to = Eigen::Vector3d::Zero();
  Eigen::Vector3d singular = Eigen::Vector3d::Zero();
  double residual = 0.0;
  unsigned swapped = 0;  // bit k: the k-th pair of parts matched crosswise
};

struct PlacementPoints {
  std::vector<Eigen::Vector3d> source, target;
  std::vector<double> weight;
};

// Weighted orthogonal Procrustes, reflections allowed (no sign correction of the SVD).
PlacementFit placement_procrustes(const PlacementPoints& pts) {
  PlacementFit fit;
  double total = 0.0;
  for (std::size_t i = 0; i < pts.weight.size(); ++i) {
    total += pts.weight[i];
    fit.from += pts.weight[i] * pts.source[i];
    fit.to += pts.weight[i] * pts.target[i];
  }
  fit.from /= std::max(total, 1e-300);
  fit.to /= std::max(total, 1e-300);
  Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < pts.weight.size(); ++i)
    h += pts.weight[i] * (pts.source[i] - fit.from) * (pts.target[i] - fit.to).transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  fit.rotation = svd.matrixV() * svd.matrixU().transpose();
  fit.singular = svd.singularValues();
  for (std::size_t i = 0; i < pts.weight.size(); ++i) {
    fit.residual += pts.weight[i] * (fit.rotation * (pts.source[i] - fit.from) + fit.to - pts.target[i]).squaredNorm();
  }
  return fit;
}

}  // namespace

std::vector<Eigen::Vector3d> map_placement(const PaintedPlacement& painted, const PlacementFrame& target,
                                           PlacementFrom from) {
  const PlacementFrame& source = painted.frame;
  if (!painted.valid) return {};
  const std::size_t labels = std::min(source.label.size(), target.label.size());
  // Every label on both meshes; the labels with two parts on both (left and right) also as parts.
  PlacementPoints base;
  std::vector<int> pairs;  // labels
  int shared = 0;
  for (std::size_t l = 0; l < labels; ++l) {
    const PlacedPart& s = source.label[l];
    const PlacedPart& t = target.label[l];
    if (!(s.area > 0.0) || !(t.area > 0.0)) continue;
    ++shared;
    base.source.push_back(s.centroid);
    base.target.push_back(t.centroid);
    base.weight.push_back(std::min(s.area, t.area));
    if (source.parts[l].size() == 2 && target.parts[l].size() == 2 && pairs.size() < 10) {
      pairs.push_back(static_cast<int>(l));
    }
  }
  if (shared < 3) return {};
  auto points_for = [&](unsigned swapped) {
    PlacementPoints pts = base;
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      const auto l = static_cast<std::size_t>(pairs[k]);
      const bool cross = (swapped >> k) & 1u;
      for (int i = 0; i < 2; ++i) {
        const int j = cross ? 1 - i : i;
        pts.source.push_back(source.parts[l][static_cast<std::size_t>(i)].centroid);
        pts.target.push_back(target.parts[l][static_cast<std::size_t>(j)].centroid);
        pts.weight.push_back(std::min(source.parts[l][static_cast<std::size_t>(i)].area,
                                      target.parts[l][static_cast<std::size_t>(j)].area));
      }
    }
    return pts;
  };
  PlacementFit best;
  bool any = false;
  const unsigned combos = 1u << pairs.size();
  for (unsigned s = 0; s < combos; ++s) {
    PlacementFit f = placement_procrustes(points_for(s));
    f.swapped = s;
    if (!any || f.residual < best.residual) best = f;
    any = true;
  }
  // Collinear correspondences leave a rotation about their line free: no prior.
  if (!(best.singular[0] > 0.0) || best.singular[1] < 1e-6 * best.singular[0]) return {};
  std::vector<PlacementFit> fits{best};
  if (!pairs.empty()) {
    PlacementFit mirror = placement_procrustes(points_for((combos - 1) & ~best.swapped));
    mirror.swapped = (combos - 1) & ~best.swapped;
    fits.push_back(mirror);
  }
  std::vector<Eigen::Vector3d> out;
  const auto L = static_cast<std::size_t>(painted.label);
  const bool on_target = painted.label >= 0 && L < labels && target.label[L].area > 0.0;
  for (const PlacementFit& f : fits) {
    if (from == PlacementFrom::Part && on_target) {
      // The painted part's own centroid and its match on the target under this assignment.
      PlacedPart s = source.label[L], t = target.label[L];
      for (std::size_t k = 0; k < pairs.size(); ++k) {
        if (static_cast<std::size_t>(pairs[k]) != L || painted.part < 0 || painted.part > 1) continue;
        const bool cross = (f.swapped >> k) & 1u;
        s = source.parts[L][static_cast<std::size_t>(painted.part)];
        t = target.parts[L][static_cast<std::size_t>(cross ? 1 - painted.part : painted.part)];
      }
      const double grow = std::sqrt(t.area / std::max(s.area, 1e-300));
      out.push_back(f.rotation * (painted.at - s.centroid) * grow + t.centroid);
    } else {
      out.push_back(f.rotation * (painted.at - f.from) + f.to);
    }
  }
  return out;
}

}  // namespace graft::select
