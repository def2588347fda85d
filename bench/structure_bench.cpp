// Structural mode benchmarks (issue 19): the Reeb graph with its sub-part descriptors of one
// mesh, and the matching of two graphs, with sizes beside.
#include <filesystem>

#include "bench/bench.hpp"
#include "core/mesh/io.hpp"
#include "core/structure/match.hpp"

namespace graft::bench::structure_bench {
namespace {

namespace fs = std::filesystem;

const Registration reg{
    "structure", [](const Context& ctx) {
      std::vector<Row> rows;
      if (ctx.shared_dir.empty()) return rows;
      const fs::path dir = fs::path(ctx.shared_dir) / "data" / "psb" / "Human";
      const fs::path pa = dir / "19.off", pb = dir / "17.off";
      if (!fs::exists(pa) || !fs::exists(pb)) return rows;
      LoadOptions lo;
      lo.load_labels = false;
      const Mesh a = load_mesh(pa, lo), b = load_mesh(pb, lo);
      for (const auto f : {structure::Function::Geodesic, structure::Function::Centroid}) {
        structure::ReebOptions o;
        o.function = f;
        structure::ReebGraph ga, gb;
        const Timing t = measure(ctx.repeats, [&] { ga = structure::build_reeb_graph(a, o); });
        gb = structure::build_reeb_graph(b, o);
        const std::string fn = structure::to_string(f);
        rows.push_back(Row{"structure/reeb/" + fn + "/psb-human-19",
                           {{"vertices", a.num_vertices()}, {"faces", a.num_faces()}, {"nodes", ga.nodes.size()}},
                           t.wall_ms,
                           2000.0,
                           {{"cpu_ms", t.cpu_ms},
                            {"function_ms", ga.function_ms},
                            {"graph_ms", ga.graph_ms},
                            {"descriptor_ms", ga.descriptor_ms}}});
        for (bool with : {true, false}) {
          structure::MatchOptions mo;
          mo.structure = with;
          structure::Matching m;
          // As `graft match` runs it: the node placements (one pass over each mesh's faces) included.
          const Timing tm = measure(ctx.repeats, [&] {
            m = structure::match_graphs(ga, gb, mo, structure::node_placement(a, ga), structure::node_placement(b, gb));
          });
          rows.push_back(Row{"structure/match/" + fn + (with ? "" : "/geometry-only") + "/psb-human-19-17",
                             {{"source_nodes", ga.nodes.size()},
                              {"target_nodes", gb.nodes.size()},
                              {"source_vertices", a.num_vertices()},
                              {"target_vertices", b.num_vertices()}},
                             tm.wall_ms,
                             50.0,
                             {{"cpu_ms", tm.cpu_ms}, {"pairs", m.pairs.size()}}});
        }
      }
      return rows;
    }};

}  // namespace
}  // namespace graft::bench::structure_bench
