#include "core/correspond/evaluate.hpp"

#include <chrono>
#include <cmath>
#include <map>

#include "core/select/landmarks.hpp"

namespace graft::correspond {
namespace {

struct ErrorTally {
  double zero = 0, w01 = 0, w025 = 0, sum = 0, count = 0;
  void add(double e) {
    count += 1;
    sum += e;
    zero += e == 0;
    w01 += e <= 0.1;
    w025 += e <= 0.25;
  }
  MethodScore score() const {
    MethodScore s;
    if (count == 0) return s;
    s.zero_error = zero / count;
    s.within_01 = w01 / count;
    s.within_025 = w025 / count;
    s.mean_error = sum / count;
    return s;
  }
};

nlohmann::json method_json(const MethodScore& s) {
  return {{"zero_error", s.zero_error},
          {"within_0.1", s.within_01},
          {"within_0.25", s.within_025},
          {"mean_error", s.mean_error}};
}

}  // namespace

nlohmann::json SplitScore::to_json() const {
  return {{"meshes", meshes},
          {"vertices", vertices},
          {"argmax", method_json(argmax)},
          {"argmax_refined", method_json(argmax_refined)},
          {"lap", method_json(lap)},
          {"lap_refined", method_json(lap_refined)},
          {"timings_ms", {{"network", network_ms}, {"lap", lap_ms}, {"refinement", refinement_ms}}}};
}

SplitScore evaluate_on_meshes(const Network& net, const CorrespondModel& model, const GroundTruthMesh& reference,
                              const std::vector<GroundTruthMesh>& meshes) {
  const Surface& ref = model.reference;
  const double scale = 1.0 / std::sqrt(surface_area(ref));
  // Geodesic distances on the reference (along its edges) from each true vertex, computed once.
  std::map<int, std::vector<double>> from_truth;
  auto error = [&](int truth, int got) {
    if (truth == got) return 0.0;
    auto it = from_truth.find(truth);
    if (it == from_truth.end()) {
      std::vector<double> d;
      edge_dijkstra(ref, {truth}, d);
      it = from_truth.emplace(truth, std::move(d)).first;
    }
    return it->second[got] * scale;
  };
  ErrorTally am, amr, lp, lpr;
  SplitScore out;
  for (const GroundTruthMesh& g : meshes) {
    const std::vector<int> truth = ground_truth_targets(reference, g);
    MapOptions argmax_options;
    argmax_options.assignment = Assignment::Argmax;
    const ReferenceMap a = map_to_reference(net, model, g.mesh, argmax_options);
    const ReferenceMap l = map_to_reference(net, model, g.mesh, MapOptions{});
    out.network_ms += l.times.network;
    out.lap_ms += l.times.assignment;
    out.refinement_ms += l.times.refinement;
    for (std::size_t v = 0; v < truth.size(); ++v) {
      if (truth[v] < 0) continue;
      am.add(error(truth[v], a.argmax[v]));
      amr.add(error(truth[v], a.map[v]));
      lp.add(error(truth[v], l.assigned[v]));
      lpr.add(error(truth[v], l.map[v]));
    }
    ++out.meshes;
    out.vertices += g.mesh.num_vertices();
  }
  out.argmax = am.score();
  out.argmax_refined = amr.score();
  out.lap = lp.score();
  out.lap_refined = lpr.score();
  return out;
}

}  // namespace graft::correspond

namespace graft::correspond {

LandmarkScore evaluate_landmarks(const Network& net, const CorrespondModel& model,
                                 const std::vector<std::pair<const Mesh*, const Mesh*>>& pairs,
                                 const MapOptions& options) {
  LandmarkScore out;
  double sum = 0, w01 = 0, w025 = 0, ms = 0;
  for (const auto& [a, b] : pairs) {
    const std::vector<select::Landmark> la = select::find_landmarks(*a), lb = select::find_landmarks(*b);
    const PairMap pm = correspond_pair(net, model, *a, *b, options);
    ms += pm.total_ms;
    const double scale = 1.0 / std::sqrt(surface_area(b->to_surface()));
    for (const select::Landmark& l : la) {
      const select::Landmark* match = nullptr;
      for (const select::Landmark& m : lb)
        if (m.name == l.name) match = &m;
      if (!match || match->vertices.empty()) continue;
      const std::vector<double> d = select::edge_distances(*b, match->vertices);
      for (int v : l.vertices) {
        const double e = d[pm.map[v]] * scale;
        sum += std::isfinite(e) ? e : 1.0;
        w01 += e <= 0.1;
        w025 += e <= 0.25;
        ++out.points;
      }
    }
    ++out.pairs;
  }
  if (out.points > 0) {
    out.within_01 = w01 / out.points;
    out.within_025 = w025 / out.points;
    out.mean_error = sum / out.points;
  }
  if (out.pairs > 0) out.mean_pair_ms = ms / out.pairs;
  return out;
}

}  // namespace graft::correspond
