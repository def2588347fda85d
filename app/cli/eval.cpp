// `graft eval retrieval --db DIR [--json FILE]`: the retrieval evaluation of METHOD §5 (the
// transfer evaluation is in eval_transfer.cpp).
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <iostream>
#include <map>
#include <set>
#include <tuple>

#include <tbb/parallel_for.h>

#include "app/cli/command.hpp"
#include "app/cli/eval_structure.hpp"
#include "app/cli/eval_transfer.hpp"
#include "app/cli/options.hpp"
#include "core/label/evaluate.hpp"
#include "core/mesh/io.hpp"
#include "core/select/evaluate.hpp"
#include "core/structure/cache.hpp"
#include "core/structure/query.hpp"
#include "core/synth/canonical.hpp"
#include "core/util/atomic_file.hpp"
#include "core/util/json_fields.hpp"
#include "core/util/error.hpp"

namespace graft::cli::eval_command {
namespace {

namespace fs = std::filesystem;

struct Args {
  std::string db, json;
  std::vector<std::string> normalizations{"max", "area"};
  std::vector<std::string> groups;  // only these categories
  std::vector<std::string> energies{"code", "paper", "balanced"};
  std::string absent = select::to_string(select::kDefaultAbsent);
  int k_ring = 3;
  std::string protocol = "auto";  // part | subpart | landmarks | auto (subpart when the db has canonical coordinates)
  std::string extent = select::to_string(select::kDefaultExtent);
  std::string placement_from;  // add_placement_flags
  select::AnswerOptions answer;
  bool tip_dims = false;            // the older spelling of --extra-dims tips
  std::string extra_dims = "none";  // none | tips | balls | part | part+mesh
  std::string structural;           // landmarks: also the structural mode with this function ("": not)
  int worst = 0;                    // landmarks: write this many of the worst answers
  std::string worst_dir;
  select::SubpartOptions subpart;
  select::FitOptions fit;
  IndexingFlags flags;
};

// The `a.worst` lowest-IoU answers of the first fitted retriever at the smallest radius: the
// disk, the answer and the truth as selection files in `a.worst_dir` (for `graft render`), and a
// line each in the JSON and on stderr.
void write_worst_cases(const Args& a, const select::QueryIndex& index, const std::vector<select::Retriever>& retrievers,
                       const select::FitOptions& fit, const select::AnswerOptions& answer,
                       std::vector<select::LandmarkCase>& cases, nlohmann::json& out) {
  const select::Retriever* chosen = nullptr;
  for (const auto& r : retrievers) {
    if (!r.same_label && !r.hypersphere && !chosen) chosen = &r;
  }
  if (!chosen || a.subpart.radii.empty()) return;
  const double radius = *std::min_element(a.subpart.radii.begin(), a.subpart.radii.end());
  std::vector<select::LandmarkCase> pick;
  for (const auto& c : cases) {
    if (c.retriever == chosen->name && c.radius == radius) pick.push_back(c);
  }
  std::sort(pick.begin(), pick.end(), [](const auto& x, const auto& y) {
    return std::tie(x.iou, x.source, x.target, x.landmark) < std::tie(y.iou, y.source, y.target, y.landmark);
  });
  if (pick.size() > static_cast<std::size_t>(a.worst)) pick.resize(static_cast<std::size_t>(a.worst));
  const fs::path dir = a.worst_dir.empty() ? fs::path(".") : fs::path(a.worst_dir);
  fs::create_directories(dir);
  const auto& entries = index.database().entries();
  for (std::size_t k = 0; k < pick.size(); ++k) {
    const auto& c = pick[k];
    const auto sets = select::landmark_case_sets(index, c, *chosen, fit, answer);
    const std::string stem = "worst" + std::to_string(k);
    save_selection(sets.disk, dir / (stem + "_disk.txt"));
    save_selection(sets.answer, dir / (stem + "_answer.txt"));
    save_selection(sets.truth, dir / (stem + "_truth.txt"));
    out["worst"].push_back({{"landmark", c.landmark},
                            {"source", entries[c.source].path.string()},
                            {"target", entries[c.target].path.string()},
                            {"radius", c.radius},
                            {"iou", c.iou},
                            {"hit", c.hit},
                            {"files", (dir / stem).string() + "_{disk,answer,truth}.txt"}});
    std::cerr << "worst " << k << ": " << c.landmark << " " << entries[c.source].path.string() << " -> "
              << entries[c.target].path.string() << " IoU " << c.iou << (c.hit ? " (hit)" : "") << "\n";
  }
}

// One normalization's scores into out["scores"][n], with each category's mean; the categories
// seen are added to `categories`.
void record_retrieval_scores(const select::ScoreTable& scores, const std::string& n, std::set<std::string>& categories,
                             nlohmann::json& out) {
  for (const auto& [retriever, by_group] : scores) {
    for (const auto& [g, by_label] : by_group) {
      if (g.empty()) continue;
      categories.insert(g);
      double sum = 0;
      int count = 0;
      for (const auto& [label, sc] : by_label) {
        out["scores"][n][retriever][g]["labels"][label] = sc.mean();
        out["scores"][n][retriever][g]["counts"][label] = sc.count;
        // The category's mean is over the IoU keys (labels, or radii), not the hit rates.
        if (label.find('/') != std::string::npos) continue;
        sum += sc.mean();
        ++count;
      }
      out["scores"][n][retriever][g]["mean"] = count ? sum / count : 0.0;
    }
  }
}

// The tables on stdout, one row per category and (sub-part protocols) per radius, one column per
// normalization x retriever; the per-radius and overall means also go into `out`.
void print_retrieval_tables(const Args& a, const std::vector<select::Retriever>& retrievers,
                            const std::set<std::string>& categories, bool per_radius, bool subpart, bool landmarks,
                            nlohmann::json& out) {
  std::printf("%-12s", "category");
  std::vector<std::pair<std::string, std::string>> columns;
  for (const auto& n : a.normalizations) {
    for (const auto& r : retrievers) {
      if (r.same_label && n != a.normalizations.front()) continue;
      columns.emplace_back(n, r.name);
      std::printf(" %22s", (r.same_label ? r.name : r.name + "/" + n).c_str());
    }
  }
  std::printf("\n");
  std::map<std::pair<std::string, std::string>, std::pair<double, int>> overall;
  for (const auto& g : categories) {
    std::printf("%-12s", g.c_str());
    for (const auto& c : columns) {
      const auto& cell = out["scores"][c.first][c.second][g]["mean"];
      const double v = cell.is_number() ? cell.get<double>() : 0.0;
      overall[c].first += v;
      overall[c].second += 1;
      std::printf(" %22.3f", v);
    }
    std::printf("\n");
  }
  if (per_radius) {
    // Per radius, the mean over families (and for landmarks, the hit rate, empty answers and the
    // landmark's distance to the answer).
    out["radii"] = a.subpart.radii;
    if (subpart) out["seeds"] = a.subpart.seeds;
    std::printf("\n%-12s", "radius");
    for (const auto& c : columns) {
      std::printf(" %22s", (c.second == "same-label" ? c.second : c.second + "/" + c.first).c_str());
    }
    std::printf("\n");
    std::vector<std::string> keys;
    for (double r : a.subpart.radii) {
      keys.push_back(select::radius_key(r));
      if (landmarks) {
        for (const char* m : {"/hit", "/empty", "/distance"}) keys.push_back(select::radius_key(r) + m);
      }
    }
    for (const std::string& key : keys) {
      std::printf("%-12s", key.c_str());
      for (const auto& c : columns) {
        double sum = 0;
        int count = 0;
        for (const auto& g : categories) {
          const auto& cell = out["scores"][c.first][c.second][g]["labels"][key];
          if (cell.is_number()) {
            sum += cell.get<double>();
            ++count;
          }
        }
        const double m = count ? sum / count : 0.0;
        out["per_radius"][c.first][c.second][key] = m;
        std::printf(" %22.3f", m);
      }
      std::printf("\n");
    }
  }
  std::printf("%-12s", "mean");
  for (const auto& c : columns) {
    const double m = overall[c].second ? overall[c].first / overall[c].second : 0.0;
    out["mean"][c.first][c.second] = m;
    std::printf(" %22.3f", m);
  }
  std::printf("\n");
}

// The retrievers compared: the hypersphere, the chosen energies, the same-label bound.
std::vector<select::Retriever> compared_retrievers(const std::vector<std::string>& energies) {
  for (const auto& e : energies) select::parse_energy(e);  // an unknown name is an error
  std::vector<select::Retriever> retrievers;
  for (const auto& r : select::default_retrievers()) {
    if (r.hypersphere || r.same_label ||
        std::find(energies.begin(), energies.end(), select::to_string(r.energy)) != energies.end()) {
      retrievers.push_back(r);
    }
  }
  return retrievers;
}

// --extra-dims, an experiment of the evaluation (QueryIndex::Extra).
select::QueryIndex::Extra parse_extra_dims(const std::string& extra_name) {
  using Extra = select::QueryIndex::Extra;
  const std::map<std::string, Extra> extras{{"none", Extra::None},
                                            {"tips", Extra::Tips},
                                            {"balls", Extra::Balls},
                                            {"part", Extra::Part},
                                            {"part+mesh", Extra::PartBoth},
                                            {"agd", Extra::Agd},
                                            {"mirror", Extra::Mirror},
                                            {"midline", Extra::Midline},
                                            {"tips+agd", Extra::TipsAgd},
                                            {"tips+mirror", Extra::TipsMirror},
                                            {"tips+midline", Extra::TipsMidline},
                                            {"second", Extra::Second},
                                            {"tips+second", Extra::TipsSecond},
                                            {"hks", Extra::Hks},
                                            {"wks", Extra::Wks},
                                            {"tips+hks", Extra::TipsHks},
                                            {"tips+wks", Extra::TipsWks}};
  if (!extras.count(extra_name)) {
    throw InputError("unknown --extra-dims '" + extra_name +
                     "' (use none, tips, balls, part, part+mesh, agd, mirror, midline, tips+agd, tips+mirror, "
                     "tips+midline, second, tips+second, hks, wks, tips+hks or tips+wks)");
  }
  return extras.at(extra_name);
}

// The structural mode as a retriever (`--structural FUNCTION`): each mesh's Reeb graph (from
// the graph cache), the painted disk's nodes matched onto each target, the matched nodes' faces as
// the answer. No label and no descriptor is read, as in `graft query --mode structural`.
select::Retriever structural_retriever(const semantic::Database& db, const std::string& function,
                                       const IndexingFlags& flags) {
  structure::ReebOptions options;
  options.function = structure::parse_function(function);
  const structure::GraphCacheUse cache{!flags.no_cache, flags.cache_dir};
  const auto& entries = db.entries();
  auto graphs = std::make_shared<std::vector<structure::ReebGraph>>(entries.size());
  auto placements = std::make_shared<std::vector<std::vector<Vec3>>>(entries.size());
  tbb::parallel_for(std::size_t{0}, entries.size(), [&](std::size_t e) {
    if (!entries[e].mesh) return;
    (*graphs)[e] = structure::cached_reeb_graph(*entries[e].mesh, options, cache);
    (*placements)[e] = structure::node_placement(*entries[e].mesh, (*graphs)[e]);
  });
  select::Retriever r;
  r.name = "structural/" + function;
  r.answer = [graphs, placements, &db](int s, const std::vector<int>& disk, int t) {
    const auto& entries = db.entries();
    const auto& gs = (*graphs)[static_cast<std::size_t>(s)];
    const std::vector<int> painted = structure::painted_nodes(*entries[s].mesh, gs, disk);
    return structure::answer_on(gs, (*placements)[static_cast<std::size_t>(s)], painted, *entries[t].mesh,
                                (*graphs)[static_cast<std::size_t>(t)], {}, &(*placements)[static_cast<std::size_t>(t)])
        .selected;
  };
  return r;
}

int run_retrieval(const Args& a) {
  const auto options = database_options(a.flags, "index");
  const semantic::Database db = semantic::Database::open(a.db, options);
  warn_about_entries(db);
  if (db.num_labeled() == 0) throw InputError(a.db + ": the database has no labeled mesh");
  const std::vector<std::string> group = entry_categories(db, a.db, a.groups);
  select::FitOptions fit = a.fit;
  fit.k_ring = a.k_ring;
  std::vector<select::Retriever> retrievers = compared_retrievers(a.energies);
  if (!a.structural.empty()) {
    if (a.protocol != "landmarks") throw InputError("--structural needs --protocol landmarks");
    retrievers.push_back(structural_retriever(db, a.structural, a.flags));
  }
  const select::AbsentLabel absent = select::parse_absent(a.absent);
  // Sub-part retrieval needs the generator's canonical coordinates next to every mesh.
  std::vector<synth::CanonicalCoords> canonical(db.entries().size());
  bool any_canonical = false;
  for (std::size_t i = 0; i < db.entries().size(); ++i) {
    const fs::path& p = db.entries()[i].path;
    const fs::path c = p.parent_path() / (p.stem().string() + "_canonical.csv");
    if (fs::exists(c)) {
      canonical[i] = synth::read_canonical_csv(c);
      any_canonical = true;
    }
  }
  if (a.protocol != "part" && a.protocol != "subpart" && a.protocol != "landmarks" && a.protocol != "auto") {
    throw InputError("unknown protocol '" + a.protocol + "' (use part, subpart, landmarks or auto)");
  }
  const bool landmarks = a.protocol == "landmarks";
  const bool subpart = a.protocol == "subpart" || (a.protocol == "auto" && any_canonical);
  if (subpart && !any_canonical)
    throw InputError(a.db +
                     ": no <stem>_canonical.csv beside the meshes (sub-part retrieval needs a generated database)");
  select::AnswerOptions answer = a.answer;
  answer.extent = select::parse_extent(a.extent);
  apply_placement_flags(answer, a.placement_from);
  if (!(answer.scale > 0.0)) throw InputError("--scale must be above 0");
  const bool per_radius = subpart || landmarks;
  nlohmann::json out{{"db", a.db},
                     {"protocol", landmarks ? "landmark sub-part retrieval on labeled meshes (METHOD §5)"
                                  : subpart ? "sub-part retrieval (METHOD §5)"
                                            : "part retrieval (METHOD §5)"},
                     {"extent", a.extent},
                     {"tip_dims", a.tip_dims},
                     {"extra_dims", a.tip_dims ? "tips" : a.extra_dims},
                     {"scale", answer.scale},
                     {"instance_fraction", answer.instance_fraction},
                     {"axis_cap", answer.axis_cap},
                     {"keep_to_labels", answer.keep_to_labels},
                     {"placement_weight", answer.placement_weight},
                     {"placement_floor", answer.placement_floor},
                     {"placement_cap", answer.placement_cap},
                     {"placement_from", a.placement_from},
                     {"method", a.flags.method},
                     {"absent", a.absent},
                     {"k_ring", a.k_ring},
                     {"margin", fit.margin},
                     {"growth", fit.growth},
                     {"fit_center", fit.fit_center},
                     {"extent_prior", fit.extent_prior},
                     {"extent_floor", fit.extent_floor}};
  // The generator's twins (manifest.json's same_creature_as) are never each other's targets.
  std::vector<std::string> creature(db.entries().size());
  if (subpart) {
    std::vector<std::string> warnings;
    const auto keys = label::creature_keys(a.db, warnings);
    for (const auto& w : warnings) std::cerr << "warning: " << w << "\n";
    for (std::size_t i = 0; i < db.entries().size(); ++i) {
      const auto it = keys.find(fs::absolute(db.entries()[i].path).lexically_normal());
      creature[i] = it != keys.end() ? it->second : db.entries()[i].path.string();
    }
    out["twins_kept_apart"] = !keys.empty();
  }
  const select::QueryIndex::Extra extra = parse_extra_dims(a.tip_dims ? "tips" : a.extra_dims);
  std::set<std::string> categories;
  for (const auto& n : a.normalizations) {
    const select::QueryIndex index(db, semantic::parse_normalization(n), absent, extra);
    select::ScoreTable scores;
    if (landmarks) {
      std::vector<select::LandmarkCase> cases;
      const bool keep = a.worst > 0 && n == a.normalizations.front();
      select::evaluate_landmark_retrieval(index, group, retrievers, fit, answer, a.subpart.radii, scores,
                                          keep ? &cases : nullptr);
      if (keep) write_worst_cases(a, index, retrievers, fit, answer, cases, out);
    } else if (subpart) {
      select::evaluate_subpart_retrieval(index, group, canonical, retrievers, fit, answer, a.subpart, scores, creature);
    } else {
      select::evaluate_part_retrieval(index, group, retrievers, fit, answer, scores);
    }
    record_retrieval_scores(scores, n, categories, out);
  }
  print_retrieval_tables(a, retrievers, categories, per_radius, subpart, landmarks, out);
  if (!a.json.empty()) write_text_atomically(a.json, json_fields::dump(out, 2));
  return 0;
}

const Registration reg{
    "eval", "evaluations of METHOD §5 (retrieval, transfer) and of the structural mode", [](CLI::App& cmd) {
      auto a = std::make_shared<Args>();
      cmd.require_subcommand(1);
      CLI::App* r = cmd.add_subcommand("retrieval", "part retrieval IoU per category and label, baselines beside");
      r->add_option("--db", a->db, "labeled database; categories are its sub-folders")->required();
      r->add_option("--json", a->json, "write every score here");
      r->add_option("--normalization", a->normalizations, "normalizations to compare (max, area, none)")
          ->capture_default_str();
      r->add_option("--category", a->groups, "only these categories (sub-folder names)");
      r->add_option("--protocol", a->protocol,
                    "part (PSB labels), subpart (brush disks, generated database), landmarks "
                    "(brush disks around landmarks of labeled meshes), auto")
          ->capture_default_str();
      r->add_option("--extent", a->extent, "answer size: share (the painted share of each mesh) or ellipsoid (q < 1)")
          ->capture_default_str();
      r->add_option("--scale", a->answer.scale, "share: answer size times the painted share")->capture_default_str();
      r->add_flag("--tip-dims", a->tip_dims,
                  "experiment: add the distance to each label's tips to the descriptor (= --extra-dims tips)");
      r->add_option("--extra-dims", a->extra_dims,
                    "experiment: dimensions beside the label distances (none; tips; balls, the area "
                    "of edge-distance balls at two scales; part, the distances normalized per "
                    "part instead; part+mesh, both; agd, the average geodesic distance; mirror, the "
                    "symmetry plane's distance and normal angle; midline, the distance to the symmetry "
                    "plane's midline; second, each label's distance to its second-nearest part; tips+agd, "
                    "tips+mirror, tips+midline, tips+second; hks, wks, the heat or wave kernel signature "
                    "at 4 scales; tips+hks, tips+wks)")
          ->capture_default_str();
      r->add_option("--structural", a->structural,
                    "landmarks: also score the structural mode (Reeb graphs, no labels read) with this function "
                    "(geodesic or centroid)");
      r->add_option("--worst", a->worst,
                    "landmarks: write the disk, answer and truth of this many worst answers "
                    "(smallest radius) as selection files")
          ->capture_default_str();
      r->add_option("--worst-dir", a->worst_dir, "landmarks: folder of the --worst files");
      r->add_flag("--keep-to-labels", a->answer.keep_to_labels,
                  "experiment, share: the answer keeps to the labels the painting lies on");
      r->add_option("--axis-cap", a->answer.axis_cap,
                    "share: longest axis when ranking by q (normalized units; 0 = off)")
          ->capture_default_str();
      add_placement_flags(*r, a->answer, a->placement_from);
      r->add_option("--instance-fraction", a->answer.instance_fraction,
                    "share: size a further occurrence must reach to be kept")
          ->capture_default_str();
      r->add_option("--radius", a->subpart.radii, "subpart, landmarks: disk radii, fractions of the bounding diagonal")
          ->capture_default_str();
      r->add_option("--seeds", a->subpart.seeds, "subpart: disks per source mesh and radius")->capture_default_str();
      r->add_option("--k-ring", a->k_ring, "rings of negatives")->capture_default_str();
      r->add_option("--energy", a->energies, "energies to compare (balanced, code, paper)")->capture_default_str();
      r->add_option("--absent", a->absent, "what a label the target lacks means (far, skip)")->capture_default_str();
      r->add_option("--margin", a->fit.margin, "balanced energy: margin around q = 1")->capture_default_str();
      r->add_option("--growth", a->fit.growth, "balanced energy: reward for larger axes")->capture_default_str();
      r->add_option("--fit-center", a->fit.fit_center, "balanced energy: fit the center too")->capture_default_str();
      r->add_option("--extent-prior", a->fit.extent_prior,
                    "balanced: no axis beyond this times the painting and ring's spread in its "
                    "dimension, plus --extent-floor (0 = off, the fit before issue 15)")
          ->capture_default_str();
      r->add_option("--extent-floor", a->fit.extent_floor, "see --extent-prior (normalized units)")
          ->capture_default_str();
      add_indexing_flags(*r, a->flags);
      CLI::App* t = nullptr;
      auto transfer = eval_transfer::add_subcommand(cmd, t);
      CLI::App* st = nullptr;
      auto structure = eval_structure::add_subcommand(cmd, st);
      return [a, r, t, transfer, st, structure]() -> int {
        if (r->parsed()) return run_retrieval(*a);
        if (t->parsed()) return transfer();
        if (st->parsed()) return structure();
        return 2;
      };
    }};

}  // namespace
}  // namespace graft::cli::eval_command
