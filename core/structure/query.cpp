#include "core/structure/query.hpp"

#include <algorithm>

#include "core/mesh/topology.hpp"

namespace graft::structure {

StructuralAnswer answer_on(const ReebGraph& source, const std::vector<Vec3>& source_placement,
                           const std::vector<int>& painted, const Mesh& target, const ReebGraph& target_graph,
                           const MatchOptions& options, const std::vector<Vec3>* target_placement) {
  StructuralAnswer out;
  const Matching m = source_placement.empty()
                         ? match_graphs(source, target_graph, options)
                         : match_graphs(source, target_graph, options, source_placement,
                                        target_placement ? *target_placement : node_placement(target, target_graph));
  out.match_ms = m.ms;
  std::vector<char> face_on(target.num_faces(), 0);
  double cost = 0, weight = 0;
  for (int v : painted) {
    const int t = m.reach.empty() ? m.source_to_target[v] : m.reach[v];
    if (t < 0) continue;
    out.nodes.emplace_back(v, t);
    cost += source.nodes[v].area * m.reach_cost[v], weight += source.nodes[v].area;
    for (int f : target_graph.nodes[t].faces) face_on[f] = 1;
  }
  if (weight > 0) out.cost = cost / weight;
  const TriMesh& tri = target.tri();
  for (auto fh : tri.faces())
    if (face_on[fh.idx()])
      for (auto vh : tri.fv_range(fh)) out.selected.push_back(vh.idx());
  std::sort(out.selected.begin(), out.selected.end());
  out.selected.erase(std::unique(out.selected.begin(), out.selected.end()), out.selected.end());
  const std::vector<double> va = vertex_areas(target);
  for (auto& r : connected_regions(target, out.selected)) {
    StructuralRegion region;
    for (int v : r) region.area += va[v];
    region.vertices = std::move(r);
    out.regions.push_back(std::move(region));
  }
  return out;
}

std::shared_ptr<const ReebGraph> GraphCache::get(const std::string& key, const Mesh& mesh) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (auto it = graphs_.find(key); it != graphs_.end()) return it->second;
  }
  auto graph = std::make_shared<const ReebGraph>(cached_reeb_graph(mesh, options_, disk_));
  std::lock_guard<std::mutex> lock(mutex_);
  return graphs_.emplace(key, std::move(graph)).first->second;
}

}  // namespace graft::structure
