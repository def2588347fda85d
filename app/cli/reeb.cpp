// `graft reeb MESH --json FILE`: the extended Reeb graph, its patches and descriptors.
#include <iostream>

#include "app/cli/command.hpp"
#include "app/cli/structure_options.hpp"
#include "core/mesh/io.hpp"
#include "core/util/atomic_file.hpp"
#include "core/util/json_fields.hpp"

namespace graft::cli::reeb_command {
namespace {

struct ReebArgs {
  std::string mesh, json, node_labels;
  ReebFlags flags;
};

int run_reeb(const ReebArgs& a) {
  LoadOptions lo;
  lo.load_labels = false;  // the structure needs none
  const Mesh mesh = load_mesh(a.mesh, lo);
  for (const auto& w : mesh.warnings) std::cerr << "warning: " << w << "\n";
  bool cached = false;
  const structure::ReebGraph g = a.flags.graph(mesh, &cached);
  for (const auto& w : g.warnings) std::cerr << "warning: " << w << "\n";
  nlohmann::json j = g.to_json();
  j["mesh"] = a.mesh;
  j["function"] = a.flags.function;
  j["vertices"] = mesh.num_vertices();
  j["faces_total"] = mesh.num_faces();
  j["cached"] = cached;  // timings_ms are then those of the stored computation
  if (!a.node_labels.empty()) {
    // The decomposition as a labels file, one label a node, so that `graft render` can show it.
    Labels l;
    for (std::size_t k = 0; k < g.nodes.size(); ++k) l.names.push_back("node" + std::to_string(k));
    l.face = g.face_node;
    save_psb_labels(l, a.node_labels);
  }
  write_text_atomically(a.json, json_fields::dump(j, 1));
  return 0;
}

const Registration reg{"reeb", "the extended Reeb graph of a mesh (nodes, arcs, sub-part descriptors)",
                       [](CLI::App& cmd) {
                         auto a = std::make_shared<ReebArgs>();
                         cmd.add_option("mesh", a->mesh, "mesh (.off .obj .ply .stl)")->required();
                         cmd.add_option("--json", a->json, "write the graph here")->required();
                         cmd.add_option("--node-labels", a->node_labels,
                                        "also write the patches as a PSB labels file (label nodeK: node K)");
                         add_reeb_flags(cmd, a->flags);
                         return [a] { return run_reeb(*a); };
                       }};

}  // namespace
}  // namespace graft::cli::reeb_command
