// `graft label train|apply|pair|eval`: learned labeling after van Kaick et al. 2011, "Prior
// Knowledge for Part Correspondence" (core/label).
#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>

#include "app/cli/command.hpp"
#include "core/label/evaluate.hpp"
#include "core/label/joint.hpp"
#include "core/label/model.hpp"
#include "core/mesh/io.hpp"
#include "core/util/atomic_file.hpp"
#include "core/util/json_fields.hpp"
#include "core/util/error.hpp"

namespace graft::cli::label_command {
namespace {

namespace fs = std::filesystem;

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

LoadOptions bare_mesh() {
  LoadOptions o;
  o.load_labels = false;
  return o;
}

struct Args {
  std::string db, out, model, mesh, mesh_b, json;
  double nu = -1.0;  // < 0: the model's
  std::vector<std::string> categories;
  int rounds = label::BoostOptions{}.rounds;
  int faces_per_mesh = label::TrainOptions{}.max_faces_per_mesh;
  int splits = 5;
  unsigned seed = label::SplitOptions{}.seed;
  double train_fraction = 0.6;
  bool unary_only = false;
  std::string context = "on";
};

void print_warnings(const label::Dataset& d) {
  for (const auto& w : d.warnings) std::fprintf(stderr, "warning: %s\n", w.c_str());
}

label::TrainOptions train_options(const Args& a) {
  label::TrainOptions o;
  o.boost.rounds = a.rounds;
  o.max_faces_per_mesh = a.faces_per_mesh;
  o.context = a.context == "on"    ? label::TrainOptions::Context::on
              : a.context == "off" ? label::TrainOptions::Context::off
                                   : label::TrainOptions::Context::choose;
  return o;
}

int run_train(const Args& a) {
  const auto o = train_options(a);
  const label::Dataset data = label::load_dataset(a.db, o.features, stderr_progress("features"), a.categories);
  print_warnings(data);
  std::vector<const label::LabeledMesh*> meshes;
  for (const auto& m : data.meshes) meshes.push_back(&m);
  const auto names = label::label_space(meshes);
  const auto t0 = std::chrono::steady_clock::now();
  auto to = o;
  to.progress = stderr_progress("training");
  const label::Model model = label::train(names, label::examples(meshes, names), to);
  label::save_model(model, a.out);
  std::printf(
      "trained %zu classifiers on %zu meshes in %.1f s (%s, lambda %g, mu %g, nu %g, held-out accuracy %.3f): %s\n",
      model.labels.size(), meshes.size(), ms_since(t0) / 1000.0,
      model.stage1.empty() ? "one stage" : "two stages with context", model.params.lambda, model.params.mu,
      model.params.nu, model.info.value("holdout_accuracy", -1.0), a.out.c_str());
  return 0;
}

int run_apply(const Args& a) {
  label::Model model = label::load_model(a.model);
  if (a.unary_only) model.params = {0.0, 0.0};
  // The input is a bare mesh by definition: a label file beside it is not read (it could only
  // make the command fail, and it is often the very file --out replaces).
  const Mesh mesh = load_mesh(a.mesh, bare_mesh());
  const auto t0 = std::chrono::steady_clock::now();
  const label::PreparedMesh p = label::prepare(mesh.to_surface(), model.features);
  const auto t1 = std::chrono::steady_clock::now();
  const label::LabelResult r = label::apply(model, p);
  const double label_ms = ms_since(t1);
  save_psb_labels(label::to_labels(model, r.labels), a.out);
  std::printf("labeled %d faces in %.0f ms (features %.0f ms, classifiers + graph cut %.0f ms): %s\n", mesh.num_faces(),
              ms_since(t0), p.feature_ms, label_ms, a.out.c_str());
  return 0;
}

int run_pair(const Args& a) {
  const label::Model model = label::load_model(a.model);
  // Before any feature is computed.
  if (!model.assignment.trained)
    throw InputError(a.model +
                     ": the labeling model has no assignment classifier for joint labeling (it was "
                     "trained on fewer than two meshes, or by an older graft: model version 1); train it again");
  const Mesh ma = load_mesh(a.mesh, bare_mesh()), mb = load_mesh(a.mesh_b, bare_mesh());
  const auto t0 = std::chrono::steady_clock::now();
  const label::PreparedMesh pa = label::prepare(ma.to_surface(), model.features);
  const label::PreparedMesh pb = label::prepare(mb.to_surface(), model.features);
  label::JointOptions jo;
  jo.nu = a.nu;
  const label::JointResult r = label::label_pair(model, pa, pb, jo);
  fs::create_directories(a.out);
  std::string sa = fs::path(a.mesh).stem().string(), sb = fs::path(a.mesh_b).stem().string();
  if (sa == sb) sa += "_a", sb += "_b";
  const fs::path la = fs::path(a.out) / (sa + "_labels.txt"), lb = fs::path(a.out) / (sb + "_labels.txt");
  save_psb_labels(label::to_labels(model, r.a.labels), la);
  save_psb_labels(label::to_labels(model, r.b.labels), lb);
  // The part correspondence: the segments of one label on both meshes.
  nlohmann::json parts = nlohmann::json::array();
  for (int l = 0; l < static_cast<int>(model.labels.size()); ++l) {
    double area_a = 0, area_b = 0;
    int fa = 0, fb = 0;
    for (std::size_t f = 0; f < r.a.labels.size(); ++f)
      if (r.a.labels[f] == l) area_a += pa.graph.area[f], ++fa;
    for (std::size_t f = 0; f < r.b.labels.size(); ++f)
      if (r.b.labels[f] == l) area_b += pb.graph.area[f], ++fb;
    if (fa == 0 && fb == 0) continue;
    parts.push_back({{"label", model.labels[l]},
                     {"faces_a", fa},
                     {"faces_b", fb},
                     {"area_fraction_a", area_a / pa.graph.total_area},
                     {"area_fraction_b", area_b / pb.graph.total_area},
                     {"matched", fa > 0 && fb > 0}});
  }
  const nlohmann::json out{{"mesh_a", a.mesh},
                           {"mesh_b", a.mesh_b},
                           {"labels_a", la.string()},
                           {"labels_b", lb.string()},
                           {"inter_mesh_arcs", r.inter_arcs},
                           {"nu", r.nu},
                           {"parts", parts}};
  write_text_atomically(fs::path(a.out) / "correspondence.json", json_fields::dump(out, 2));
  std::printf("jointly labeled %d + %d faces in %.0f ms (%d inter-mesh arcs, nu %g): %s\n", ma.num_faces(),
              mb.num_faces(), ms_since(t0), r.inter_arcs, r.nu, a.out.c_str());
  return 0;
}

void print_table(const label::Evaluation& ev, bool cross) {
  // van Kaick et al. 2011, Table 1.
  const std::map<std::string, double> paper{{"human", 90}, {"fourleg", 82}, {"hand", 80}, {"octopus", 96},
                                            {"ant", 96},   {"bird", 86},    {"fish", 92}, {"airplane", 92}};
  std::printf("%-12s %6s %8s %9s %8s %10s %10s %10s %10s %8s%s\n", "category", "meshes", "faces", "eq5_joint", "eq5",
              "eq5_unary", "acc_joint", "face_acc", "acc_unary", "paper", cross ? "  train_s  nu" : "");
  double sum = 0, sumu = 0, sumj = 0;
  auto pct = [](double x) {
    char b[16] = "-";
    if (std::isfinite(x)) std::snprintf(b, sizeof b, "%.1f%%", 100 * x);
    return std::string(b);
  };
  for (const auto& c : ev.categories) {
    const auto it = paper.find(label_key(c.category));
    char p[16] = "-";
    if (it != paper.end()) std::snprintf(p, sizeof p, "%.0f%%", it->second);
    std::printf("%-12s %6d %8.0f %9s %7.1f%% %9.1f%% %10s %9.1f%% %9.1f%% %8s", c.category.c_str(), c.meshes,
                c.faces_mean, pct(c.eq5_joint).c_str(), 100 * c.eq5, 100 * c.eq5_unary, pct(c.accuracy_joint).c_str(),
                100 * c.accuracy, 100 * c.accuracy_unary, p);
    if (cross) {
      std::printf("  %7.1f ", c.train_ms / 1000.0);
      for (std::size_t k = 0; k < c.nu.size(); ++k) std::printf("%s%g", k ? "," : " ", c.nu[k]);
    }
    std::printf("\n");
    sum += c.eq5;
    sumu += c.eq5_unary;
    sumj += c.eq5_joint;
  }
  if (!ev.categories.empty())
    std::printf("%-12s %6s %8s %9s %7.1f%% %9.1f%%\n", "mean", "", "", pct(sumj / ev.categories.size()).c_str(),
                100 * sum / ev.categories.size(), 100 * sumu / ev.categories.size());
}

int run_eval(const Args& a) {
  label::Evaluation ev;
  nlohmann::json out{{"db", a.db},
                     {"protocol", "Eq. 5 of van Kaick et al. 2011 per pair of meshes, mean per category"}};
  if (!a.model.empty()) {
    const label::Model model = label::load_model(a.model);
    const label::Dataset data = label::load_dataset(a.db, model.features, stderr_progress("features"), a.categories);
    print_warnings(data);
    ev = label::evaluate(model, data);
    out["model"] = a.model;
  } else {
    label::SplitOptions so;
    so.splits = a.splits;
    so.seed = a.seed;
    so.train_fraction = a.train_fraction;
    so.train = train_options(a);
    const label::Dataset data = label::load_dataset(a.db, so.train.features, stderr_progress("features"), a.categories);
    print_warnings(data);
    ev = label::cross_validate(data, so, stderr_progress("splits"));
    out["splits"] = a.splits;
    out["seed"] = a.seed;
    out["train_fraction"] = a.train_fraction;
  }
  print_table(ev, a.model.empty());
  if (!a.json.empty()) {
    out.update(ev.to_json());
    write_text_atomically(a.json, json_fields::dump(out, 2));
  }
  return 0;
}

const Registration reg{
    "label", "learned labeling of unlabeled meshes (van Kaick et al. 2011)", [](CLI::App& cmd) {
      auto a = std::make_shared<Args>();
      cmd.require_subcommand(1);
      CLI::App* train = cmd.add_subcommand("train", "learns a labeling model from the labeled meshes of DIR");
      train->add_option("--db", a->db, "folder of labeled meshes (recursive)")->required();
      train->add_option("--out", a->out, "model file to write")->required();
      train->add_option("--category", a->categories, "only these sub-folders");
      train->add_option("--rounds", a->rounds, "boosting rounds per label")->capture_default_str();
      train->add_option("--faces-per-mesh", a->faces_per_mesh, "training faces drawn per mesh")->capture_default_str();
      train
          ->add_option("--context", a->context,
                       "contextual label features (a second classifier stage): on, off, or choose (kept if "
                       "better on the held-out meshes)")
          ->check(CLI::IsMember({"choose", "on", "off"}))
          ->capture_default_str();

      CLI::App* apply = cmd.add_subcommand("apply", "labels a mesh; writes PSB _labels.txt");
      apply->add_option("--model", a->model, "model from `graft label train`")->required();
      apply->add_option("mesh", a->mesh, "mesh to label")->required();
      apply->add_option("--out", a->out, "labels file to write (PSB format)")->required();
      apply->add_flag("--unary-only", a->unary_only, "most probable label per face, no graph cut");

      CLI::App* pair =
          cmd.add_subcommand("pair", "joint labeling of two meshes: both label files and the part correspondence");
      pair->add_option("--model", a->model, "model from `graft label train`")->required();
      pair->add_option("mesh_a", a->mesh, "first mesh")->required();
      pair->add_option("mesh_b", a->mesh_b, "second mesh")->required();
      pair->add_option("--out-dir", a->out, "folder for <stem>_labels.txt of both and correspondence.json")->required();
      pair->add_option("--nu", a->nu,
                       "weight of the inter-mesh term (Eq. 4); default: the model's, from its grid search");

      CLI::App* eval = cmd.add_subcommand("eval", "Eq. 5 accuracy (van Kaick et al. 2011) per pair and per category");
      eval->add_option("--model", a->model, "model to evaluate; without it, train and test on splits of each category");
      eval->add_option("--db", a->db, "folder of labeled meshes; categories are its sub-folders")->required();
      eval->add_option("--json", a->json, "write every score here");
      eval->add_option("--category", a->categories, "only these sub-folders");
      eval->add_option("--splits", a->splits, "without --model: random splits per category")->capture_default_str();
      eval->add_option("--seed", a->seed,
                       "without --model: seed of the splits (1: the development splits every design choice was "
                       "scored on; any other: splits no choice has seen)")
          ->capture_default_str();
      eval->add_option("--train-fraction", a->train_fraction, "without --model: training share of each category")
          ->capture_default_str();
      eval->add_option("--rounds", a->rounds, "without --model: boosting rounds per label")->capture_default_str();
      eval->add_option("--faces-per-mesh", a->faces_per_mesh, "without --model: training faces drawn per mesh")
          ->capture_default_str();
      eval->add_option("--context", a->context, "without --model: as for train (on, off, choose)")
          ->check(CLI::IsMember({"choose", "on", "off"}))
          ->capture_default_str();
      return [a, train, apply, pair, eval]() -> int {
        if (train->parsed()) return run_train(*a);
        if (apply->parsed()) return run_apply(*a);
        if (pair->parsed()) return run_pair(*a);
        if (eval->parsed()) return run_eval(*a);
        return 2;
      };
    }};

}  // namespace
}  // namespace graft::cli::label_command
