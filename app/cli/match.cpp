// `graft match --source A --target B --json FILE [--transfer-labels OUT_labels.txt]`: structural
// sub-part matching of two meshes' Reeb graphs; with --transfer-labels, A's faces get the labels
// of B's matched nodes (A's own labels are never read).
#include <chrono>
#include <iostream>

#include "app/cli/command.hpp"
#include "app/cli/structure_options.hpp"
#include "core/mesh/io.hpp"
#include "core/util/atomic_file.hpp"
#include "core/util/json_fields.hpp"
#include "core/util/timing.hpp"

namespace graft::cli::match_command {
namespace {

struct MatchArgs {
  std::string source, target, json, transfer, target_labels;
  ReebFlags flags;
  structure::MatchOptions match;
  structure::RefineOptions refine;
};

int run_match(const MatchArgs& a) {
  const bool transfer = !a.transfer.empty();
  LoadOptions lo_source;
  lo_source.load_labels = false;  // never read: the transfer must not see them
  LoadOptions lo_target;
  lo_target.load_labels = transfer;
  lo_target.require_labels = transfer;
  if (!a.target_labels.empty()) lo_target.labels = a.target_labels;
  const Mesh source = load_mesh(a.source, lo_source);
  const Mesh target = load_mesh(a.target, lo_target);
  for (const Mesh* m : {&source, &target})
    for (const auto& w : m->warnings) std::cerr << "warning: " << w << "\n";
  bool cached_source = false, cached_target = false;
  auto t0 = std::chrono::steady_clock::now();
  const structure::ReebGraph gs = a.flags.graph(source, &cached_source);
  const double reeb_source = ms_since(t0);
  t0 = std::chrono::steady_clock::now();
  const structure::ReebGraph gt = a.flags.graph(target, &cached_target);
  const double reeb_target = ms_since(t0);
  for (const auto* g : {&gs, &gt})
    for (const auto& w : g->warnings) std::cerr << "warning: " << w << "\n";
  const structure::Matching m = structure::match_graphs(gs, gt, a.match, structure::node_placement(source, gs),
                                                        structure::node_placement(target, gt));
  nlohmann::json j = structure::to_json(m, gs, gt);
  j["source"] = a.source;
  j["target"] = a.target;
  j["function"] = a.flags.function;
  j["structure"] = a.match.structure;
  j["timings_ms"] = {{"reeb_source", reeb_source}, {"reeb_target", reeb_target}, {"match", m.ms}};
  j["cached"] = {{"source", cached_source}, {"target", cached_target}};  // graphs read from the cache
  if (transfer) {
    t0 = std::chrono::steady_clock::now();
    const Labels labels = structure::transfer_labels(gs, source, gt, target, m, a.refine);
    j["timings_ms"]["transfer"] = ms_since(t0);
    j["refine_reach"] = a.refine.reach;
    // Labels first, then the JSON that reports them, each atomically.
    save_psb_labels(labels, a.transfer);
    j["transfer_labels"] = a.transfer;
  }
  write_text_atomically(a.json, json_fields::dump(j, 1));
  return 0;
}

const Registration reg{"match", "structural sub-part matching of two meshes (Reeb graphs)", [](CLI::App& cmd) {
                         auto a = std::make_shared<MatchArgs>();
                         cmd.add_option("--source", a->source, "mesh A (its labels are never read)")->required();
                         cmd.add_option("--target", a->target, "mesh B")->required();
                         cmd.add_option("--json", a->json, "write the matched node pairs here")->required();
                         cmd.add_option("--transfer-labels", a->transfer,
                                        "write A's labels taken from B's matched nodes (PSB _labels.txt)");
                         cmd.add_option("--target-labels", a->target_labels,
                                        "B's label file (default: found next to B)");
                         add_reeb_flags(cmd, a->flags);
                         add_match_flags(cmd, a->match);
                         add_refine_flags(cmd, a->refine);
                         return [a] { return run_match(*a); };
                       }};

}  // namespace
}  // namespace graft::cli::match_command
