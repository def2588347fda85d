#include "core/correspond/correspond.hpp"

#include <chrono>
#include <cmath>

#include "core/util/error.hpp"

namespace graft::correspond {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since_correspond(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

}  // namespace

NetInput prepare_input(const Mesh& mesh, const Surface& surface, const CorrespondModel& model) {
  NetInput in;
  in.features = input_features(mesh, surface, model.features, model.label_names);
  in.neighbours = nearest_along_surface(surface, model.neighbours);
  in.lle = lle_weights(surface.vertices, in.neighbours);
  if (model.shape.architecture == Architecture::MultiScale) {
    Csr adjacency = vertex_neighbours(surface.faces, surface.num_vertices());
    std::vector<Vec3> points = surface.vertices;
    for (int l = 0; l < kMultiScaleLevels; ++l) {
      CoarseLevel c = graclus_coarsen(adjacency, points);
      NetLevel level;
      level.members = std::move(c.members);
      level.parent = std::move(c.parent);
      level.neighbours = nearest_along_graph(c.adjacency, c.points, model.neighbours);
      in.coarse.push_back(std::move(level));
      adjacency = std::move(c.adjacency);
      points = std::move(c.points);
    }
  }
  return in;
}

Network network_from_model(const CorrespondModel& model) {
  Network net(model.shape, 1);
  net.set_weights(model.weights);
  return net;
}

ReferenceMap map_to_reference(const Network& net, const CorrespondModel& model, const Mesh& mesh, const MapOptions& o) {
  const int nr = model.reference.num_vertices();
  if (mesh.num_vertices() > o.max_size_ratio * nr)
    throw InputError(mesh.origin + ": " + std::to_string(mesh.num_vertices()) + " vertices, more than " +
                     std::to_string(static_cast<int>(o.max_size_ratio)) + " times the model's reference (" +
                     std::to_string(nr) + "); simplify it or train a model on finer meshes");
  ReferenceMap out;
  auto t0 = Clock::now();
  const Surface surface = mesh.to_surface();
  NetInput in = prepare_input(mesh, surface, model);
  out.times.features = ms_since_correspond(t0);
  t0 = Clock::now();
  const Candidates c = net.predict(in, o.candidates);
  out.times.network = ms_since_correspond(t0);
  t0 = Clock::now();
  out.argmax = argmax_assignment(c);
  if (o.assignment == Assignment::Lap) {
    LapAssignment lap = lap_assignment(c, nr);
    out.assigned = std::move(lap.map);
    out.lap_kept_argmax = lap.kept_argmax;
  } else {
    out.assigned = out.argmax;
  }
  out.times.assignment = ms_since_correspond(t0);
  t0 = Clock::now();
  if (o.refine) {
    const Refinement r = refine_outliers(surface, in.neighbours, out.assigned, model.reference.vertices,
                                         surface_area(model.reference), o.theta, o.beta);
    out.map = r.map;
    out.outliers = r.outliers;
  } else {
    out.map = out.assigned;
  }
  out.times.refinement = ms_since_correspond(t0);
  return out;
}

PairMap correspond_pair(const Network& net, const CorrespondModel& model, const Mesh& source, const Mesh& target,
                        const MapOptions& o) {
  const auto t0 = Clock::now();
  const ReferenceMap a = map_to_reference(net, model, source, o);
  const ReferenceMap b = map_to_reference(net, model, target, o);
  PairMap out;
  auto t1 = Clock::now();
  out.map = compose_through_reference(a.map, b.map, model.reference);
  out.times.features = a.times.features + b.times.features;
  out.times.network = a.times.network + b.times.network;
  out.times.assignment = a.times.assignment + b.times.assignment + ms_since_correspond(t1);
  out.times.refinement = a.times.refinement + b.times.refinement;
  out.source_outliers = a.outliers;
  out.target_outliers = b.outliers;
  out.total_ms = ms_since_correspond(t0);
  return out;
}

}  // namespace graft::correspond
