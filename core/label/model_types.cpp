#include "core/label/model_types.hpp"

#include <chrono>
#include <set>

#include "core/util/error.hpp"
#include "core/util/timing.hpp"

namespace graft::label {
namespace {

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ", ") + x;
  return s;
}

}  // namespace

PreparedMesh prepare(const Surface& surface, const FeatureOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  PreparedMesh p;
  p.surface = surface;
  p.graph = face_graph(surface);
  p.features = face_features(surface, p.graph, options, &p.sources);
  p.feature_ms = ms_since(t0);
  return p;
}

int Model::find(const std::string& name) const {
  const std::string key = label_key(name);
  for (std::size_t i = 0; i < labels.size(); ++i)
    if (label_key(labels[i]) == key) return static_cast<int>(i);
  return -1;
}

std::vector<int> model_labels_of(const Model& m, const Labels& labels, const std::string& origin) {
  std::vector<int> map(labels.names.size(), -1);
  std::vector<std::string> missing;
  std::set<int> used(labels.face.begin(), labels.face.end());
  for (std::size_t i = 0; i < labels.names.size(); ++i) {
    map[i] = m.find(labels.names[i]);
    if (map[i] < 0 && used.count(static_cast<int>(i))) missing.push_back(labels.names[i]);
  }
  if (!missing.empty())
    throw InputError(origin + ": the model was trained for other labels: it lacks " + join(missing) +
                     " (model labels: " + join(m.labels) + ")");
  std::vector<int> out(labels.face.size(), -1);
  for (std::size_t f = 0; f < labels.face.size(); ++f) out[f] = labels.face[f] >= 0 ? map[labels.face[f]] : -1;
  return out;
}

Labels to_labels(const Model& m, const std::vector<int>& face) {
  Labels l;
  l.names = m.labels;
  l.face = face;
  return l;
}

}  // namespace graft::label
