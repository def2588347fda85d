#pragma once
// The structural answer on one mesh (Biasotti et al. 2006, "Sub-part correspondence using structure
// and geometry"): the painted region's Reeb-graph nodes, matched onto the target's
// graph, and the target faces of the matched nodes, as connected regions. Labels are read on
// neither side. Used by `graft query --mode structural` and by the window's structural mode.
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include "core/mesh/mesh.hpp"
#include "core/structure/cache.hpp"
#include "core/structure/match.hpp"
#include "core/structure/reeb_graph.hpp"

namespace graft::structure {

struct StructuralRegion {
  std::vector<int> vertices;  // ascending
  double area = 0.0;          // mesh units squared
};

struct StructuralAnswer {
  std::vector<int> selected;               // every vertex of a matched node's faces, ascending
  std::vector<StructuralRegion> regions;   // `selected` as connected pieces
  std::vector<std::pair<int, int>> nodes;  // (painted source node, its target node)
  // The mean d of those pairs, each painted node weighted by its patch's area: how alike the
  // answer is to the painting (lower first in the window's ranking). 1 when nothing matched.
  double cost = 1.0;
  double match_ms = 0.0;
};

// `painted`: painted_nodes() of the source graph for the selection. `source_placement`:
// node_placement() of the source (empty: the matching without placements);
// `target_placement`: the target's, computed here when null.
StructuralAnswer answer_on(const ReebGraph& source, const std::vector<Vec3>& source_placement,
                           const std::vector<int>& painted, const Mesh& target, const ReebGraph& target_graph,
                           const MatchOptions& options = {}, const std::vector<Vec3>* target_placement = nullptr);

// Reeb graphs by key (a mesh's path), built once: a database's graphs take about 0.3 s each for
// 15k vertices, and a structural query needs every one of them. Kept in memory, and read from
// (or written to) the disk cache `disk` the first time. Thread-safe; a graph is built outside
// the lock, so two threads asking for one key may both build it (the first one kept).
class GraphCache {
 public:
  explicit GraphCache(ReebOptions options = {}, GraphCacheUse disk = {}) : options_(options), disk_(std::move(disk)) {}
  std::shared_ptr<const ReebGraph> get(const std::string& key, const Mesh& mesh);
  const ReebOptions& options() const { return options_; }
  const GraphCacheUse& disk() const { return disk_; }

 private:
  ReebOptions options_;
  GraphCacheUse disk_;
  std::mutex mutex_;
  std::map<std::string, std::shared_ptr<const ReebGraph>> graphs_;
};

}  // namespace graft::structure
