// Dense correspondence (TC-NET, core/correspond): one pair of meshes mapped through a model, each
// step timed, with the sizes beside. The pair is PSB Human 17 and 19 (15.9k and 15.5k vertices,
// the size); the model is a trained one from assets/correspond/ when
// present, else an untrained network of the same shape (the speed does not depend on the
// weights, except the LAP's, which untrained probabilities make harder: many conflicts).
#include <chrono>
#include <filesystem>

#include "bench/bench.hpp"
#include "core/correspond/correspond.hpp"
#include "core/mesh/io.hpp"
#include "core/synth/creature.hpp"

namespace graft::bench::correspond_bench {
namespace {

namespace fs = std::filesystem;
namespace cr = graft::correspond;

std::vector<Row> psb_human_pair(const Context& ctx) {
  const fs::path dir = fs::path(ctx.shared_dir) / "data" / "psb" / "Human";
  if (ctx.shared_dir.empty() || !fs::is_directory(dir)) return {};
  const Mesh a = load_mesh(dir / "17.off");
  const Mesh b = load_mesh(dir / "19.off");
  cr::CorrespondModel model;
  std::string which = "untrained (timing only)";
  const fs::path shipped = fs::path(GRAFT_SOURCE_DIR) / "assets" / "correspond" / "biped.gcm";
  if (fs::is_regular_file(shipped)) {
    model = cr::load_correspond_model(shipped);
    which = shipped.filename().string();
  } else {
    // The reference: the generated biped template at a third of the pair's size (within the
    // 4x a model takes, with the generator's 10% tolerance).
    synth::MeshingOptions mo;
    mo.target_vertices = a.num_vertices() / 3;
    const synth::Creature c = synth::make_creature(synth::template_params("biped"), mo);
    model.reference = c.surface;
    model.label_names = c.label_names;
    model.shape.reference_vertices = c.surface.num_vertices();
    model.shape.input_dim = static_cast<int>(c.label_names.size());
    model.weights = cr::Network(model.shape, 1).weights();
  }
  cr::set_torch_threads(0);
  const cr::Network net = cr::network_from_model(model);
  cr::PairMap pm;
  const Timing t = measure(ctx.repeats, [&] { pm = cr::correspond_pair(net, model, a, b); });
  return {{"correspond/pair/psb-human-15k",
           {{"source_vertices", a.num_vertices()},
            {"target_vertices", b.num_vertices()},
            {"reference_vertices", model.reference.num_vertices()},
            {"candidates", cr::MapOptions{}.candidates}},
           t.wall_ms,
           2000.0,
           {{"cpu_ms", t.cpu_ms},
            {"model", which},
            {"features_ms", pm.times.features},
            {"network_ms", pm.times.network},
            {"assignment_ms", pm.times.assignment},
            {"refinement_ms", pm.times.refinement}}}};
}

const Registration reg_pair("correspond/psb-human", psb_human_pair);

}  // namespace
}  // namespace graft::bench::correspond_bench
