#include "core/semantic/descriptor.hpp"

#include <tbb/parallel_for.h>

#include <cmath>
#include <limits>

#include "core/mesh/topology.hpp"
#include "core/util/error.hpp"

namespace graft::semantic {

const char* to_string(Normalization n) {
  switch (n) {
    case Normalization::None:
      return "none";
    case Normalization::MaxPerLabel:
      return "max";
    case Normalization::SqrtArea:
      return "area";
  }
  return "?";
}

Normalization parse_normalization(const std::string& name) {
  if (name == "none") return Normalization::None;
  if (name == "max") return Normalization::MaxPerLabel;
  if (name == "area") return Normalization::SqrtArea;
  throw InputError("unknown normalization '" + name + "' (use none, max or area)");
}

Eigen::VectorXd Descriptor::scale(Normalization n) const {
  Eigen::VectorXd s = Eigen::VectorXd::Ones(num_labels());
  if (n == Normalization::SqrtArea) {
    s.setConstant(area > 0 ? std::sqrt(area) : 1.0);
  } else if (n == Normalization::MaxPerLabel) {
    for (int l = 0; l < num_labels(); ++l) {
      double m = 0.0;
      for (int v = 0; v < num_vertices(); ++v) {
        const double d = distance(v, l);
        if (std::isfinite(d) && d > m) m = d;
      }
      s[l] = m > 0 ? m : 1.0;
    }
  }
  return s;
}

Eigen::MatrixXd Descriptor::normalized(Normalization n) const {
  const Eigen::VectorXd s = scale(n);
  Eigen::MatrixXd out = distance;
  for (int l = 0; l < num_labels(); ++l) out.col(l) /= s[l];
  return out;
}

Descriptor compute_descriptor(const Mesh& mesh, const DescriptorOptions& options) {
  if (!mesh.has_labels()) throw InputError(mesh.origin + ": the mesh has no labels, so it has no semantic descriptor");
  const Surface surface = mesh.to_surface();
  Descriptor d;
  d.labels = mesh.label_names();
  d.area = surface_area(mesh);
  const int nl = static_cast<int>(d.labels.size());
  d.distance.resize(surface.num_vertices(), nl);
  std::vector<std::vector<int>> sources(nl);
  for (int l = 0; l < nl; ++l) sources[l] = mesh.label_vertices(l);

  auto fill = [&](int l, const std::vector<double>& dist) {
    for (int v = 0; v < surface.num_vertices(); ++v) d.distance(v, l) = dist[v];
  };
  auto solve_all = [&](const auto& solver) {
    tbb::parallel_for(0, nl, [&](int l) { fill(l, solver.distance(sources[l])); });
  };
  switch (options.method) {
    case geodesic::Method::Heat:
      solve_all(geodesic::HeatSolver(surface));
      break;
    case geodesic::Method::ExactCgal:
      solve_all(geodesic::ExactReferenceSolver(surface));
      break;
    case geodesic::Method::Exact:
      solve_all(geodesic::ExactSolver(surface));
      break;
  }
  return d;
}

}  // namespace graft::semantic
