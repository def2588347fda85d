#include "core/correspond/features.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>

#include "core/correspond/graph.hpp"
#include <spdlog/spdlog.h>

#include "core/util/error.hpp"

namespace graft::correspond {
namespace {

std::string lower_feature_name(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

const char* to_string(FeatureKind kind) { return kind == FeatureKind::Xyz ? "xyz" : "labels"; }

FeatureKind parse_feature_kind(const std::string& name) {
  if (name == "xyz") return FeatureKind::Xyz;
  if (name == "labels") return FeatureKind::Labels;
  throw InputError("unknown feature kind '" + name + "' (labels or xyz)");
}

Eigen::MatrixXf input_features(const Mesh& mesh, const Surface& surface, FeatureKind kind,
                               const std::vector<std::string>& label_names) {
  const int n = surface.num_vertices();
  const double scale = 1.0 / std::sqrt(std::max(surface_area(surface), 1e-30));
  if (kind == FeatureKind::Xyz) {
    Vec3 mean = Vec3::Zero();
    for (const Vec3& p : surface.vertices) mean += p;
    mean /= std::max(n, 1);
    Eigen::MatrixXf f(n, 3);
    for (int v = 0; v < n; ++v) f.row(v) = ((surface.vertices[v] - mean) * scale).cast<float>().transpose();
    return f;
  }
  if (!mesh.has_labels())
    throw InputError(mesh.origin + ": no labels, and the model's features are distances to labels (" +
                     std::to_string(label_names.size()) + " labels, e.g. " +
                     (label_names.empty() ? std::string("none") : label_names.front()) + ")");
  Eigen::MatrixXf f(n, static_cast<int>(label_names.size()));
  const auto& names = mesh.label_names();
  std::vector<double> dist;
  std::vector<int> absent;
  for (std::size_t l = 0; l < label_names.size(); ++l) {
    int found = -1;
    for (std::size_t i = 0; i < names.size(); ++i)
      if (lower_feature_name(names[i]) == lower_feature_name(label_names[l])) found = static_cast<int>(i);
    const std::vector<int> sources = found >= 0 ? mesh.label_vertices(found) : std::vector<int>{};
    if (sources.empty()) {
      absent.push_back(static_cast<int>(l));
      continue;
    }
    edge_dijkstra(surface, sources, dist);
    float far = 0;
    for (int v = 0; v < n; ++v)
      if (std::isfinite(dist[v])) far = std::max(far, static_cast<float>(dist[v] * scale));
    // A vertex in a component the label does not reach: as far as the farthest reached one.
    for (int v = 0; v < n; ++v)
      f(v, static_cast<int>(l)) = std::isfinite(dist[v]) ? static_cast<float>(dist[v] * scale) : far;
  }
  if (absent.size() == label_names.size())
    throw InputError(mesh.origin + ": none of the model's labels (" + label_names.front() +
                     ", ...) is on a face, and its features are distances to them");
  // A label the mesh lacks (a FourLeg without a tail): everywhere as far as the farthest distance
  // to any label it has, i.e. "not near here", rather than a refusal.
  float farthest = 0;
  for (std::size_t l = 0; l < label_names.size(); ++l)
    if (std::find(absent.begin(), absent.end(), static_cast<int>(l)) == absent.end())
      farthest = std::max(farthest, f.col(static_cast<int>(l)).maxCoeff());
  for (int l : absent) {
    f.col(l).setConstant(farthest);
    spdlog::warn("{}: no face labeled '{}'; its distance feature is set to the farthest distance", mesh.origin,
                 label_names[l]);
  }
  return f;
}

}  // namespace graft::correspond
