#include "app/cli/eval_transfer.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <map>

#include "app/cli/options.hpp"
#include "core/transfer/evaluate.hpp"
#include "core/util/atomic_file.hpp"
#include "core/util/error.hpp"
#include "core/util/json_fields.hpp"

namespace graft::cli::eval_transfer {
namespace {

struct Args {
  std::string db, json;
  std::vector<std::string> groups;
  bool label_region = false, rim_only = false;
  transfer::TransferEvalOptions eval;
  IndexingFlags flags;
};

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t m = v.size() / 2;
  return v.size() % 2 ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

struct Summary {
  int swaps = 0, clean = 0, in_place = 0, refused = 0;
  std::vector<double> direction, gap, align, fuse;
  void add(const transfer::TransferCase& c) {
    ++swaps;
    clean += c.clean;
    in_place += c.in_place;
    refused += c.refused;
    if (!c.refused) {
      direction.insert(direction.end(), c.direction_deg.begin(), c.direction_deg.end());
      gap.push_back(c.gap_ratio);
      align.push_back(c.align_ms);
      fuse.push_back(c.fuse_ms);
    }
  }
  nlohmann::json json() const {
    auto most = [](const std::vector<double>& v) { return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()); };
    return {{"swaps", swaps},
            {"clean", clean},
            {"in_place", in_place},
            {"refused", refused},
            {"in_place_share", swaps ? static_cast<double>(in_place) / swaps : 0.0},
            {"median_direction_deg", median(direction)},
            {"max_direction_deg", most(direction)},
            {"median_gap_over_diagonal", median(gap)},
            {"median_align_ms", median(align)},
            {"max_align_ms", most(align)},
            {"median_fuse_ms", median(fuse)},
            {"max_fuse_ms", most(fuse)}};
  }
  void print(const std::string& name) const {
    auto most = [](const std::vector<double>& v) { return v.empty() ? 0.0 : *std::max_element(v.begin(), v.end()); };
    std::printf("%-12s %5d %5d %8d %7d %9.1f %8.1f %10.4f %8.1f %8.1f %8.1f %8.1f\n", name.c_str(), swaps, clean,
                in_place, refused, median(direction), most(direction), median(gap), median(align), most(align),
                median(fuse), most(fuse));
  }
};

int run(const Args& a) {
  const auto options = database_options(a.flags, "index");
  const semantic::Database db = semantic::Database::open(a.db, options);
  warn_about_entries(db);
  if (db.num_labeled() == 0) throw InputError(a.db + ": the database has no labeled mesh");
  const std::vector<std::string> group = entry_categories(db, a.db, a.groups);
  const select::QueryIndex index(db);
  transfer::TransferEvalOptions o = a.eval;
  o.query_region = !a.label_region;
  o.swap.align.whole_region = !a.rim_only;
  o.swap.fuse.weights = o.swap.align.weights;
  if (o.pairs < 1) throw InputError("--pairs must be 1 or more");
  const auto result = transfer::evaluate_transfer(index, group, o, [](int done, int total) {
    std::cerr << "\rswaps: " << done << " / " << total << std::flush;
    if (done == total) std::cerr << "\n";
  });

  const auto& entries = db.entries();
  nlohmann::json out{{"protocol", "swaps of every part label between meshes of a category (METHOD §5)"},
                     {"db", a.db},
                     {"split", o.split},
                     {"pairs", o.pairs},
                     {"region", o.query_region ? "query" : "label"},
                     {"alignment", o.swap.align.whole_region ? "whole region + rim" : "rim"},
                     {"in_place_deg", o.in_place_deg}};
  out["cases"] = nlohmann::json::array();
  std::map<std::string, Summary> by_group;
  Summary all;
  for (const auto& c : result.cases) {
    out["cases"].push_back({{"group", c.group},
                            {"label", c.label},
                            {"source", entries[c.source].path.string()},
                            {"target", entries[c.target].path.string()},
                            {"pair", c.pair},
                            {"holes", c.holes},
                            {"refused", c.refused},
                            {"reason", c.reason},
                            {"clean", c.clean},
                            {"in_place", c.in_place},
                            {"direction_deg", c.direction_deg},
                            {"components", c.components},
                            {"boundary_loops", c.boundary_loops},
                            {"manifold", c.manifold},
                            {"self_intersections", c.self_intersections},
                            {"max_gap", c.max_gap},
                            {"gap_over_diagonal", c.gap_ratio},
                            {"vertices_in", c.vertices_in},
                            {"vertices_out", c.vertices_out},
                            {"attempt", c.attempt},
                            {"tries", c.tries},
                            {"made_intersections", c.made_intersections},
                            {"timings_ms", {{"align", c.align_ms}, {"fuse", c.fuse_ms}}}});
    by_group[c.group].add(c);
    all.add(c);
  }
  out["skipped"] = nlohmann::json::array();
  for (const auto& s : result.skipped) {
    out["skipped"].push_back(
        {{"group", s.group}, {"label", s.label}, {"mesh", entries[s.mesh].path.string()}, {"reason", s.reason}});
  }
  std::printf("%-12s %5s %5s %8s %7s %9s %8s %10s %8s %8s %8s %8s\n", "category", "swaps", "clean", "in place",
              "refused", "med dir", "max dir", "med gap/d", "med al", "max al", "med fu", "max fu");
  for (const auto& [g, s] : by_group) {
    s.print(g);
    out["summary"][g] = s.json();
  }
  all.print("all");
  out["overall"] = all.json();
  std::printf(
      "(direction error in degrees, gap over the bounding diagonal, align and fuse in ms; %zu labels skipped "
      "as not parts)\n",
      result.skipped.size());
  for (const auto& c : result.cases) {
    if (c.in_place) continue;
    std::string dirs;
    for (double d : c.direction_deg) dirs += (dirs.empty() ? "" : " ") + std::to_string(std::lround(d));
    std::printf("  not in place: %s %s %s -> %s: %s%s\n", c.group.c_str(), c.label.c_str(),
                entries[c.source].path.filename().string().c_str(), entries[c.target].path.filename().string().c_str(),
                c.refused ? c.reason.c_str() : (c.clean ? "direction" : "not clean"),
                dirs.empty() ? "" : (" [" + dirs + " deg]").c_str());
  }
  if (!a.json.empty()) write_text_atomically(a.json, json_fields::dump(out, 2));
  return 0;
}

}  // namespace

std::function<int()> add_subcommand(CLI::App& eval, CLI::App*& sub) {
  auto a = std::make_shared<Args>();
  sub = eval.add_subcommand("transfer",
                            "swaps of every part label between meshes of a category: clean, refused, "
                            "direction error, seam gap, times");
  sub->add_option("--db", a->db, "labeled database; categories are its sub-folders")->required();
  sub->add_option("--json", a->json, "write every swap here");
  sub->add_option("--category", a->groups, "only these categories (sub-folder names)");
  sub->add_option("--label", a->eval.labels, "only these labels (lower case)");
  sub->add_option("--pairs", a->eval.pairs, "(source, target) pairs per category and label")->capture_default_str();
  sub->add_option("--split", a->eval.split, "all, dev (even pairs: for tuning) or test (odd pairs: for reporting)")
      ->capture_default_str();
  sub->add_option("--in-place-deg", a->eval.in_place_deg, "largest direction error of a swap in place")
      ->capture_default_str();
  sub->add_flag("--label-region", a->label_region, "the donor is the target's label (default: the query's answer)");
  sub->add_flag("--rim-only", a->rim_only, "align by the rim alone (Léon et al. 2016, Sec. 6.1)");
  sub->add_option("--max-turn", a->eval.swap.align.max_turn_deg,
                  "largest rotation the rim ICP may add to the whole-region fit, degrees")
      ->capture_default_str();
  add_indexing_flags(*sub, a->flags);
  return [a] { return run(*a); };
}

}  // namespace graft::cli::eval_transfer
