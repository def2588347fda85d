#include "core/select/placement.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/util/error.hpp"

namespace graft::select {

const char* to_string(PlacementFrom f) { return f == PlacementFrom::Mesh ? "mesh" : "part"; }

PlacementFrom parse_placement_from(const std::string& name) {
  if (name == "mesh") return PlacementFrom::Mesh;
  if (name == "part") return PlacementFrom::Part;
  throw InputError("unknown placement frame '" + name + "' (use mesh or part)");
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

// The weighted sums of a set of point pairs that the residual of their best orthogonal fit
// depends on.
struct PlacementSums {
  double w = 0.0, squares = 0.0;  // sum of w, of w (|s|^2 + |t|^2)
  Eigen::Vector3d s = Eigen::Vector3d::Zero(), t = Eigen::Vector3d::Zero();
  Eigen::Matrix3d st = Eigen::Matrix3d::Zero();  // sum of w s t^T

  void add(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double weight) {
    w += weight;
    squares += weight * (a.squaredNorm() + b.squaredNorm());
    s += weight * a;
    t += weight * b;
    st += weight * a * b.transpose();
  }
  void add(const PlacementSums& o) {
    w += o.w;
    squares += o.squares;
    s += o.s;
    t += o.t;
    st += o.st;
  }
  double residual() const {
    const double total = std::max(w, 1e-300);
    const Eigen::Matrix3d h = st - s * t.transpose() / total;
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig;
    eig.computeDirect(h.transpose() * h, Eigen::EigenvaluesOnly);
    double singular = 0.0;
    for (int i = 0; i < 3; ++i) singular += std::sqrt(std::max(eig.eigenvalues()[i], 0.0));
    return squares - (s.squaredNorm() + t.squaredNorm()) / total - 2.0 * singular;
  }
};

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
  // The assignment of least residual, found from each point's weighted sums alone (a query
  // maps the placement onto every mesh, and a biped's six pairs make 64 assignments): the
  // residual of the best orthogonal fit is the points' spread about their weighted means minus
  // twice the sum of the singular values of their cross-covariance (Schoenemann 1966), and the
  // singular values are the square roots of the eigenvalues of H^T H (a closed-form 3 x 3
  // solve). The chosen assignment is then fitted point by point.
  PlacementSums base_sums;
  for (std::size_t i = 0; i < base.weight.size(); ++i) base_sums.add(base.source[i], base.target[i], base.weight[i]);
  std::vector<PlacementSums> pair_sums(2 * pairs.size());  // [2k + crosswise]
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    const auto l = static_cast<std::size_t>(pairs[k]);
    for (int cross = 0; cross < 2; ++cross) {
      for (std::size_t i = 0; i < 2; ++i) {
        const PlacedPart& a = source.parts[l][i];
        const PlacedPart& b = target.parts[l][cross ? 1 - i : i];
        pair_sums[2 * k + static_cast<std::size_t>(cross)].add(a.centroid, b.centroid, std::min(a.area, b.area));
      }
    }
  }
  unsigned chosen = 0;
  double least = std::numeric_limits<double>::infinity();
  const unsigned combos = 1u << pairs.size();
  for (unsigned c = 0; c < combos; ++c) {
    PlacementSums sum = base_sums;
    for (std::size_t k = 0; k < pairs.size(); ++k) sum.add(pair_sums[2 * k + ((c >> k) & 1u)]);
    const double r = sum.residual();
    if (r < least) {
      least = r;
      chosen = c;
    }
  }
  PlacementFit best = placement_procrustes(points_for(chosen));
  best.swapped = chosen;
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

double unplaced_rank_term(const PaintedPlacement& painted, double weight, double floor, double cap) {
  if (!painted.valid || !(weight > 0.0) || !(cap > 0.0)) return 0.0;
  const double s2 = painted.radius * painted.radius + floor * floor;
  return weight / std::max(s2, 1e-300) * cap * cap;
}

}  // namespace graft::select
