// `graft correspond`: dense vertex-to-vertex maps learned after Lian et al. 2022, "Topology
// Constrained Shape Correspondence" (TC-NET; core/correspond). Subcommands: train, generate (the
// FAUST-shaped split), eval; without one, maps --source onto --target.
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <iostream>
#include <memory>
#include <sstream>

#include "app/cli/command.hpp"
#include "core/correspond/correspond.hpp"
#include "core/correspond/evaluate.hpp"
#include "core/correspond/split.hpp"
#include "core/correspond/train.hpp"
#include "core/mesh/io.hpp"
#include "core/util/atomic_file.hpp"
#include "core/util/error.hpp"
#include "core/util/json_fields.hpp"
#include "core/util/progress.hpp"

namespace graft::cli::correspond_command {
namespace {

namespace fs = std::filesystem;
namespace cr = graft::correspond;

struct Args {
  // map
  std::string source, target, out, model, json, assignment = "lap";
  bool no_refine = false;
  int candidates = cr::MapOptions{}.candidates;
  // train
  std::string db, reference, features = "labels", log, architecture = "single";
  int steps = cr::TrainOptions{}.steps, batch = cr::TrainOptions{}.batch, checkpoint_every = 200;
  double lr = cr::TrainOptions{}.learning_rate, topo_lambda = cr::TrainOptions{}.topo_lambda;
  std::uint64_t seed = 1;
  bool resume = false;
  // generate
  int vertices = cr::SplitOptions{}.vertices;
  std::string family = "biped";
  int threads = 0;
  // eval
  std::string protocol = "ground-truth";
  int pair_meshes = 5;
  double max_ratio = cr::MapOptions{}.max_size_ratio;
};

double ms_since_cli(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// The models shipped in assets/correspond/ (trained by `graft correspond train`, the recipe in
// docs/CORRESPONDENCE.md): the first whose labels the mesh carries.
fs::path shipped_model_for(const Mesh& mesh) {
  const fs::path dir = fs::path(GRAFT_SOURCE_DIR) / "assets" / "correspond";
  std::vector<fs::path> models;
  if (fs::is_directory(dir))
    for (const auto& e : fs::directory_iterator(dir))
      if (e.path().extension() == ".gcm") models.push_back(e.path());
  std::sort(models.begin(), models.end());
  for (const fs::path& p : models) {
    const cr::CorrespondModel m = cr::load_correspond_model(p);
    if (m.features != cr::FeatureKind::Labels) continue;
    bool all = mesh.has_labels();
    for (const std::string& l : m.label_names) {
      bool found = false;
      for (const std::string& n : mesh.label_names()) {
        std::string a = l, b = n;
        for (char& c : a) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        for (char& c : b) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        found = found || a == b;
      }
      all = all && found;
    }
    if (all) return p;
  }
  throw InputError(mesh.origin + ": no --model given and no model in " + dir.string() +
                   " covers its labels (train one with `graft correspond train`)");
}

int run_map(const Args& a) {
  if (a.source.empty() || a.target.empty() || a.out.empty()) {
    std::cerr
        << "error: graft correspond needs --source, --target and --out (or a subcommand: train, generate, eval)\n";
    return 2;
  }
  cr::set_torch_threads(a.threads);
  const auto t0 = std::chrono::steady_clock::now();
  const Mesh source = load_mesh(a.source);
  const Mesh target = load_mesh(a.target);
  const fs::path model_path = a.model.empty() ? shipped_model_for(source) : fs::path(a.model);
  const cr::CorrespondModel model = cr::load_correspond_model(model_path);
  const double load_ms = ms_since_cli(t0);
  const cr::Network net = cr::network_from_model(model);
  cr::MapOptions o;
  o.assignment = a.assignment == "argmax" ? cr::Assignment::Argmax : cr::Assignment::Lap;
  o.refine = !a.no_refine;
  o.candidates = a.candidates;
  o.max_size_ratio = a.max_ratio;
  const cr::PairMap pm = cr::correspond_pair(net, model, source, target, o);
  std::string text;
  text.reserve(pm.map.size() * 6);
  for (int b : pm.map) text += std::to_string(b) + "\n";
  std::vector<AtomicWrite> files;
  files.push_back({a.out, [&](std::ostream& os) { os << text; }});
  if (!a.json.empty()) {
    nlohmann::json j = {{"source", a.source},
                        {"target", a.target},
                        {"model", model_path.string()},
                        {"source_vertices", source.num_vertices()},
                        {"target_vertices", target.num_vertices()},
                        {"reference_vertices", model.reference.num_vertices()},
                        {"assignment", a.assignment},
                        {"refinement", !a.no_refine},
                        {"outliers", {{"source", pm.source_outliers}, {"target", pm.target_outliers}}},
                        {"timings_ms",
                         {{"load", load_ms},
                          {"features", pm.times.features},
                          {"network", pm.times.network},
                          {"assignment", pm.times.assignment},
                          {"refinement", pm.times.refinement},
                          {"total", pm.total_ms}}}};
    const std::string js = json_fields::dump(j, 2) + "\n";
    files.push_back({a.json, [js](std::ostream& os) { os << js; }});
  }
  write_files_atomically(files);
  std::printf("mapped %d vertices of %s onto %d of %s in %.0f ms\n", source.num_vertices(), a.source.c_str(),
              target.num_vertices(), a.target.c_str(), pm.total_ms);
  return 0;
}

int run_train(const Args& a) {
  cr::set_torch_threads(a.threads);
  const std::vector<fs::path> paths = cr::ground_truth_meshes(a.db);
  if (paths.empty())
    throw InputError(a.db +
                     ": no mesh with a <stem>_canonical.csv beside it (generate them with `graft correspond "
                     "generate` or `graft generate`)");
  std::vector<cr::GroundTruthMesh> meshes;
  for (const fs::path& p : paths) meshes.push_back(cr::load_ground_truth_mesh(p));
  const cr::GroundTruthMesh reference = a.reference.empty() ? meshes.front() : cr::load_ground_truth_mesh(a.reference);
  cr::CorrespondTrainOptions o;
  o.features = cr::parse_feature_kind(a.features);
  o.architecture = cr::parse_architecture(a.architecture);
  o.net.steps = a.steps;
  o.net.batch = a.batch;
  o.net.learning_rate = a.lr;
  o.net.topo_lambda = a.topo_lambda;
  o.net.seed = a.seed;
  o.checkpoint = a.out + ".checkpoint";
  o.checkpoint_every = a.checkpoint_every;
  o.resume = a.resume;
  o.finished = a.out;
  const ProgressFn progress = stderr_progress("correspond train");
  o.on_step = [&](const cr::StepLoss& s) {
    if (s.step % 10 == 0 || s.step == a.steps) {
      char buf[128];
      std::snprintf(buf, sizeof buf, "loss %.4f topo %.5f accuracy %.3f", s.classification, s.topo, s.accuracy);
      progress(static_cast<std::size_t>(s.step), static_cast<std::size_t>(a.steps), buf);
    }
  };
  const auto t0 = std::chrono::steady_clock::now();
  cr::CorrespondModel model = cr::train_correspond_model(meshes, reference, o);
  model.training["reference_path"] = fs::absolute(reference.path).string();
  model.training["train_ms"] = ms_since_cli(t0);
  const std::string log_path = a.log.empty() ? a.out + ".log.json" : a.log;
  nlohmann::json log = {{"model", a.out},
                        {"meshes", static_cast<int>(meshes.size())},
                        {"reference", reference.path.string()},
                        {"reference_vertices", model.reference.num_vertices()},
                        {"recipe", model.training["recipe"]},
                        {"train_ms", model.training["train_ms"]},
                        {"steps", model.training["log"]}};
  cr::save_correspond_model(model, a.out);
  write_text_atomically(log_path, json_fields::dump(log, 1) + "\n");
  std::error_code ec;
  fs::remove(a.out + ".checkpoint", ec);
  const auto& steps = model.training["log"];
  std::printf("trained %s on %zu meshes (%d reference vertices) in %.0f s: loss %.4f -> %.4f\n", a.out.c_str(),
              meshes.size(), model.reference.num_vertices(), model.training["train_ms"].get<double>() / 1000,
              steps.empty() ? 0.0 : steps.front()["classification"].get<double>(),
              steps.empty() ? 0.0 : steps.back()["classification"].get<double>());
  return 0;
}

int run_generate(const Args& a) {
  cr::SplitOptions o;
  o.vertices = a.vertices;
  o.seed = a.seed;
  o.family = a.family;
  o.progress = stderr_progress("correspond generate");
  const nlohmann::json m = cr::generate_correspondence_split(a.out, o);
  std::printf("generated %zu shapes of %d vertices in %s (train/, test/)\n", m["shapes"].size(),
              m["vertices"].get<int>(), a.out.c_str());
  return 0;
}

// Landmarks on real labeled meshes: every ordered pair of the folder's first `pair_meshes`
// meshes (sorted by name).
int run_eval_landmarks(const Args& a, const cr::CorrespondModel& model) {
  std::vector<fs::path> paths;
  if (!fs::is_directory(a.db)) throw InputError(a.db + ": not a folder");
  for (const auto& e : fs::directory_iterator(a.db))
    if (e.is_regular_file() && is_mesh_file(e.path())) paths.push_back(e.path());
  std::sort(paths.begin(), paths.end());
  if (static_cast<int>(paths.size()) > a.pair_meshes) paths.resize(a.pair_meshes);
  std::vector<Mesh> meshes;
  for (const fs::path& p : paths) meshes.push_back(load_mesh(p, {true, std::nullopt, true}));
  std::vector<std::pair<const Mesh*, const Mesh*>> pairs;
  for (std::size_t i = 0; i < meshes.size(); ++i)
    for (std::size_t j = 0; j < meshes.size(); ++j)
      if (i != j) pairs.push_back({&meshes[i], &meshes[j]});
  if (pairs.empty()) throw InputError(a.db + ": fewer than two meshes to pair");
  const cr::Network net = cr::network_from_model(model);
  cr::MapOptions o;
  o.assignment = a.assignment == "argmax" ? cr::Assignment::Argmax : cr::Assignment::Lap;
  o.refine = !a.no_refine;
  o.max_size_ratio = a.max_ratio;
  const cr::LandmarkScore s = cr::evaluate_landmarks(net, model, pairs, o);
  std::printf(
      "%d ordered pairs, %d landmark points: %.1f%% within 0.1, %.1f%% within 0.25, mean error %.4f, %.0f ms a pair\n",
      s.pairs, s.points, 100 * s.within_01, 100 * s.within_025, s.mean_error, s.mean_pair_ms);
  if (!a.json.empty()) {
    nlohmann::json j = {{"model", a.model},
                        {"db", a.db},
                        {"protocol", "landmarks"},
                        {"pairs", s.pairs},
                        {"points", s.points},
                        {"within_0.1", s.within_01},
                        {"within_0.25", s.within_025},
                        {"mean_error", s.mean_error},
                        {"mean_pair_ms", s.mean_pair_ms},
                        {"assignment", a.assignment},
                        {"refinement", !a.no_refine}};
    write_text_atomically(a.json, json_fields::dump(j, 2) + "\n");
  }
  return 0;
}

int run_eval(const Args& a) {
  cr::set_torch_threads(a.threads);
  const cr::CorrespondModel model = cr::load_correspond_model(a.model);
  if (a.protocol == "landmarks") return run_eval_landmarks(a, model);
  std::string ref = a.reference;
  if (ref.empty()) ref = model.training.value("reference_path", std::string());
  if (ref.empty()) throw InputError(a.model + ": the model names no reference mesh; give --reference");
  const cr::GroundTruthMesh reference = cr::load_ground_truth_mesh(ref);
  std::vector<cr::GroundTruthMesh> meshes;
  for (const fs::path& p : cr::ground_truth_meshes(a.db)) meshes.push_back(cr::load_ground_truth_mesh(p));
  if (meshes.empty()) throw InputError(a.db + ": no mesh with canonical coordinates to evaluate on");
  const cr::Network net = cr::network_from_model(model);
  const cr::SplitScore s = cr::evaluate_on_meshes(net, model, reference, meshes);
  std::printf("%d meshes, %ld vertices\n%-16s %10s %10s %10s %10s\n", s.meshes, s.vertices, "method", "zero-error",
              "<=0.1", "<=0.25", "mean err");
  auto row = [](const char* name, const cr::MethodScore& m) {
    std::printf("%-16s %9.1f%% %9.1f%% %9.1f%% %10.4f\n", name, 100 * m.zero_error, 100 * m.within_01,
                100 * m.within_025, m.mean_error);
  };
  row("argmax", s.argmax);
  row("argmax+refine", s.argmax_refined);
  row("lap", s.lap);
  row("lap+refine", s.lap_refined);
  if (!a.json.empty()) {
    nlohmann::json j = s.to_json();
    j["model"] = a.model;
    j["db"] = a.db;
    write_text_atomically(a.json, json_fields::dump(j, 2) + "\n");
  }
  return 0;
}

const Registration reg{
    "correspond", "dense vertex-to-vertex maps learned with TC-NET (Lian et al. 2022)", [](CLI::App& cmd) {
      auto a = std::make_shared<Args>();
      cmd.require_subcommand(0, 1);
      cmd.add_option("--source", a->source, "mesh A (every vertex gets a vertex of B)");
      cmd.add_option("--target", a->target, "mesh B");
      cmd.add_option("--out", a->out, "MAP: one line per vertex of A, the 0-based index of its vertex on B");
      cmd.add_option("--model", a->model, "model from `graft correspond train` (default: a shipped one covering A)");
      cmd.add_option("--json", a->json, "timings_ms (features, network, assignment, refinement, total) and the model");
      cmd.add_option("--assignment", a->assignment, "argmax, or lap (Eq. 5 on the candidates)")
          ->check(CLI::IsMember({"argmax", "lap"}))
          ->capture_default_str();
      cmd.add_flag("--no-refine", a->no_refine, "skip the outlier refinement of Eqs. 6-7");
      cmd.add_option("--candidates", a->candidates, "reference vertices kept per vertex")->capture_default_str();
      cmd.add_option("--threads", a->threads, "libtorch threads (0: every core)")->capture_default_str();
      cmd.add_option("--max-ratio", a->max_ratio,
                     "refuse meshes with more than this many times the reference's vertices")
          ->capture_default_str();

      CLI::App* train = cmd.add_subcommand("train", "trains the dense-correspondence network (progress, resumable)");
      train->add_option("--db", a->db, "folder of meshes with <stem>_canonical.csv (recursive)")->required();
      train->add_option("--out", a->out, "model file to write (checkpoints: MODEL.checkpoint)")->required();
      train->add_option("--reference", a->reference, "the mesh whose vertices are the classes (default: the first)");
      train->add_option("--features", a->features, "labels (distances to each label) or xyz (the paper's)")
          ->check(CLI::IsMember({"labels", "xyz"}))
          ->capture_default_str();
      train
          ->add_option("--architecture", a->architecture,
                       "single (the paper's single scale) or multi (Graclus pooling, two levels)")
          ->check(CLI::IsMember({"single", "multi"}))
          ->capture_default_str();
      train->add_option("--steps", a->steps, "Adam steps")->capture_default_str();
      train->add_option("--batch", a->batch, "meshes per step")->capture_default_str();
      train->add_option("--lr", a->lr, "Adam's learning rate")->capture_default_str();
      train->add_option("--topo-lambda", a->topo_lambda, "weight of the Topo-Loss (0: off)")->capture_default_str();
      train->add_option("--seed", a->seed, "initial weights and mesh order")->capture_default_str();
      train->add_option("--checkpoint-every", a->checkpoint_every, "steps between checkpoints")->capture_default_str();
      train->add_flag("--resume", a->resume,
                      "continue from MODEL.checkpoint if present (weights, step, Adam's state), else from a finished "
                      "MODEL (--steps above its own)");
      train->add_option("--log", a->log, "JSON log of the losses (default: MODEL.log.json)");
      train->add_option("--threads", a->threads, "libtorch threads (0: every core)")->capture_default_str();

      CLI::App* gen = cmd.add_subcommand("generate", "a FAUST-shaped split: 10 bodies x 10 poses, one connectivity");
      gen->add_option("--out", a->out, "folder (train/ and test/ are written in it)")->required();
      gen->add_option("--vertices", a->vertices, "template vertex count")->capture_default_str();
      gen->add_option("--seed", a->seed, "bodies and poses")->capture_default_str();
      gen->add_option("--family", a->family, "biped or quadruped")
          ->check(CLI::IsMember({"biped", "quadruped"}))
          ->capture_default_str();

      CLI::App* eval = cmd.add_subcommand("eval", "zero-error and Princeton accuracy on meshes with ground truth");
      eval->add_option("--model", a->model, "model to evaluate")->required();
      eval->add_option("--db", a->db, "folder of meshes with canonical coordinates")->required();
      eval->add_option("--reference", a->reference, "the model's reference mesh (default: the path it recorded)");
      eval->add_option("--json", a->json, "write the scores here");
      eval->add_option("--protocol", a->protocol,
                       "ground-truth (canonical coordinates) or landmarks (real labeled meshes, ordered pairs)")
          ->check(CLI::IsMember({"ground-truth", "landmarks"}))
          ->capture_default_str();
      eval->add_option("--pair-meshes", a->pair_meshes, "landmarks: the first N meshes, all ordered pairs")
          ->capture_default_str();
      eval->add_option("--assignment", a->assignment, "landmarks: argmax or lap")
          ->check(CLI::IsMember({"argmax", "lap"}))
          ->capture_default_str();
      eval->add_flag("--no-refine", a->no_refine, "landmarks: skip the refinement");
      eval->add_option("--max-ratio", a->max_ratio, "landmarks: as for the map")->capture_default_str();
      eval->add_option("--threads", a->threads, "libtorch threads (0: every core)")->capture_default_str();
      return [a, train, gen, eval]() -> int {
        if (train->parsed()) return run_train(*a);
        if (gen->parsed()) return run_generate(*a);
        if (eval->parsed()) return run_eval(*a);
        return run_map(*a);
      };
    }};

}  // namespace
}  // namespace graft::cli::correspond_command
