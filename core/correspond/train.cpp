#include "core/correspond/train.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "core/correspond/correspond.hpp"
#include "core/mesh/io.hpp"
#include "core/util/error.hpp"

namespace graft::correspond {

GroundTruthMesh load_ground_truth_mesh(const fs::path& mesh_path) {
  GroundTruthMesh g;
  g.path = mesh_path;
  g.mesh = load_mesh(mesh_path);
  fs::path canon = mesh_path;
  canon.replace_filename(mesh_path.stem().string() + "_canonical.csv");
  if (!fs::is_regular_file(canon))
    throw InputError(mesh_path.string() + ": no " + canon.filename().string() +
                     " beside it (training needs the generator's canonical coordinates)");
  g.canonical = synth::read_canonical_csv(canon);
  if (static_cast<int>(g.canonical.vertex.size()) != g.mesh.num_vertices())
    throw InputError(canon.string() + ": " + std::to_string(g.canonical.vertex.size()) + " rows, the mesh has " +
                     std::to_string(g.mesh.num_vertices()) + " vertices");
  return g;
}

std::vector<fs::path> ground_truth_meshes(const fs::path& dir) {
  if (!fs::is_directory(dir)) throw InputError(dir.string() + ": not a folder");
  std::vector<fs::path> out;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    if (!e.is_regular_file() || !is_mesh_file(e.path())) continue;
    fs::path canon = e.path();
    canon.replace_filename(e.path().stem().string() + "_canonical.csv");
    if (fs::is_regular_file(canon)) out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<int> ground_truth_targets(const GroundTruthMesh& reference, const GroundTruthMesh& mesh) {
  return synth::nearest_canonical(reference.canonical, mesh.canonical);
}

CorrespondModel train_correspond_model(const std::vector<GroundTruthMesh>& train, const GroundTruthMesh& reference,
                                       const CorrespondTrainOptions& o) {
  if (train.empty()) throw InputError("correspondence training: no meshes with canonical coordinates");
  CorrespondModel model;
  model.features = o.features;
  model.neighbours = o.neighbours;
  model.reference = reference.mesh.to_surface();
  model.reference_name = reference.path.filename().string();
  if (o.features == FeatureKind::Labels) {
    if (!reference.mesh.has_labels())
      throw InputError(reference.path.string() + ": the reference has no labels, and the features are label distances");
    model.label_names = reference.mesh.label_names();
  }
  model.shape.architecture = o.architecture;
  if (o.architecture == Architecture::MultiScale) model.shape.widths = multi_scale_widths();
  model.shape.reference_vertices = model.reference.num_vertices();
  model.shape.kernels = o.kernels;
  model.shape.input_dim = o.features == FeatureKind::Xyz ? 3 : static_cast<int>(model.label_names.size());

  std::vector<TrainSample> samples;
  for (const GroundTruthMesh& g : train) {
    TrainSample s;
    s.input = prepare_input(g.mesh, g.mesh.to_surface(), model);
    s.target = ground_truth_targets(reference, g);
    samples.push_back(std::move(s));
  }
  Network net(model.shape, o.net.seed);
  TrainOptions to = o.net;
  nlohmann::json log = nlohmann::json::array();
  // What --resume continues: the checkpoint of an interrupted run, else the finished model (a
  // model trained for 600 steps trained on to 1,200), whose Adam moments were not kept.
  fs::path from;
  if (o.resume && !o.checkpoint.empty() && fs::is_regular_file(o.checkpoint)) {
    from = o.checkpoint;
  } else if (o.resume && !o.finished.empty() && fs::is_regular_file(o.finished)) {
    from = o.finished;
  }
  if (!from.empty()) {
    const CorrespondModel ck = load_correspond_model(from);
    if (ck.shape.architecture != model.shape.architecture || ck.shape.input_dim != model.shape.input_dim ||
        ck.shape.reference_vertices != model.shape.reference_vertices || ck.shape.widths != model.shape.widths ||
        ck.shape.kernels != model.shape.kernels)
      throw InputError(from.string() + ": the checkpoint's network differs from the one asked for (" +
                       to_string(ck.shape.architecture) + " scale, " + std::to_string(ck.shape.reference_vertices) +
                       " classes); remove it or resume with its options");
    to.first_step = ck.training.value("steps_done", 0);
    if (from == o.finished && to.first_step >= to.steps)
      throw InputError(from.string() + ": already trained for " + std::to_string(to.first_step) +
                       " steps; ask for more with --steps to train it further");
    net.set_weights(ck.weights);
    if (ck.optimizer.empty())
      spdlog::warn("{}: no optimizer state in {}; Adam's moments restart", from.string(),
                   from == o.checkpoint ? "the checkpoint" : "a finished model");
    else
      net.set_optimizer_state(ck.optimizer);
    if (ck.training.contains("log")) log = ck.training["log"];
  }
  model.training = {{"recipe",
                     {{"steps", to.steps},
                      {"batch", to.batch},
                      {"learning_rate", to.learning_rate},
                      {"decay_every", to.decay_every},
                      {"weight_decay", to.weight_decay},
                      {"topo_lambda", to.topo_lambda},
                      {"seed", to.seed},
                      {"features", to_string(o.features)},
                      {"architecture", to_string(o.architecture)},
                      {"neighbours", o.neighbours},
                      {"kernels", o.kernels},
                      {"meshes", static_cast<int>(train.size())}}},
                    {"resumed_from", to.first_step}};
  auto snapshot = [&](int steps_done, bool with_optimizer) {
    CorrespondModel m = model;
    m.weights = net.weights();
    if (with_optimizer) m.optimizer = net.optimizer_state();
    m.training["steps_done"] = steps_done;
    m.training["log"] = log;
    return m;
  };
  net.train(samples, to, [&](const StepLoss& s) {
    log.push_back({{"step", s.step}, {"classification", s.classification}, {"topo", s.topo}, {"accuracy", s.accuracy}});
    if (o.on_step) o.on_step(s);
    if (!o.checkpoint.empty() && o.checkpoint_every > 0 && s.step % o.checkpoint_every == 0)
      save_correspond_model(snapshot(s.step, true), o.checkpoint);
    return true;
  });
  return snapshot(to.steps, false);
}

}  // namespace graft::correspond
