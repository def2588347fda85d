// Dense correspondence (TC-NET, core/correspond): one pair of meshes mapped through a model, each
// step timed, with the sizes beside. The pair is PSB Human 1 and 2, each 1-to-4 subdivided to
// about 15k vertices (the size); the model is a trained one from assets/correspond/ when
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

Mesh subdivided_bench(const Mesh& m) {
  // 1-to-4 midpoint subdivision keeping each face's label.
  const Surface s = m.to_surface();
  Surface out;
  out.vertices = s.vertices;
  std::map<std::pair<int, int>, int> mid;
  auto midpoint = [&](int a, int b) {
    const auto key = std::minmax(a, b);
    auto it = mid.find(key);
    if (it != mid.end()) return it->second;
    out.vertices.push_back(0.5 * (s.vertices[a] + s.vertices[b]));
    return mid[key] = out.num_vertices() - 1;
  };
  Labels labels;
  const Labels in = m.labels();
  labels.names = in.names;
  for (int f = 0; f < s.num_faces(); ++f) {
    const Tri& t = s.faces[f];
    const int ab = midpoint(t[0], t[1]), bc = midpoint(t[1], t[2]), ca = midpoint(t[2], t[0]);
    for (const Tri& n : {Tri{t[0], ab, ca}, Tri{ab, t[1], bc}, Tri{ca, bc, t[2]}, Tri{ab, bc, ca}}) {
      out.faces.push_back(n);
      labels.face.push_back(in.face[f]);
    }
  }
  Mesh r = Mesh::from_surface(out, m.origin + " (subdivided)");
  r.set_labels(labels);
  return r;
}

std::vector<Row> psb_human_pair(const Context& ctx) {
  const fs::path dir = fs::path(ctx.shared_dir) / "data" / "psb" / "Human";
  if (ctx.shared_dir.empty() || !fs::is_directory(dir)) return {};
  const Mesh a = subdivided_bench(load_mesh(dir / "1.off"));
  const Mesh b = subdivided_bench(load_mesh(dir / "11.off"));
  cr::CorrespondModel model;
  std::string which = "untrained (timing only)";
  const fs::path shipped = fs::path(GRAFT_SOURCE_DIR) / "assets" / "correspond" / "biped.gcm";
  if (fs::is_regular_file(shipped)) {
    model = cr::load_correspond_model(shipped);
    which = shipped.filename().string();
  } else {
    // The reference: the generated biped template at a quarter of the pair's size (the largest
    // a model takes them at).
    synth::MeshingOptions mo;
    mo.target_vertices = a.num_vertices() / 4 + 100;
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
  return {{"correspond/pair/psb-human-subdivided",
           {{"source_vertices", a.num_vertices()}, {"target_vertices", b.num_vertices()},
            {"reference_vertices", model.reference.num_vertices()}, {"candidates", cr::MapOptions{}.candidates}},
           t.wall_ms,
           2000.0,
           {{"cpu_ms", t.cpu_ms}, {"model", which}, {"features_ms", pm.times.features}, {"network_ms", pm.times.network},
            {"assignment_ms", pm.times.assignment}, {"refinement_ms", pm.times.refinement}}}};
}

const Registration reg_pair("correspond/psb-human", psb_human_pair);

}  // namespace
}  // namespace graft::bench::correspond_bench
