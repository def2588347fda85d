#include "app/cli/options.hpp"

#include <algorithm>
#include <filesystem>
#include <iostream>

#include "core/select/query.hpp"
#include "core/util/error.hpp"
#include "core/util/text.hpp"

namespace graft::cli {

void add_indexing_flags(CLI::App& cmd, IndexingFlags& flags) {
  cmd.add_option("--method", flags.method, "geodesics: exact (window propagation) or heat (fast)")
      ->check(CLI::IsMember({"exact", "heat"}))
      ->capture_default_str();
  cmd.add_option("--cache-dir", flags.cache_dir,
                 "descriptor cache folder (default: $GRAFT_CACHE_DIR or ~/.cache/graft)");
  cmd.add_flag("--no-cache", flags.no_cache, "neither read nor write the descriptor cache");
  cmd.add_option("--threads", flags.threads, "worker threads (0: every core)")->capture_default_str();
}

geodesic::Method parse_method(const std::string& name) {
  if (name == "exact") return geodesic::Method::Exact;
  if (name == "heat") return geodesic::Method::Heat;
  throw InputError("unknown geodesic method '" + name + "' (use exact or heat)");
}

semantic::DatabaseOptions database_options(const IndexingFlags& flags, const std::string& task) {
  semantic::DatabaseOptions o;
  o.method = parse_method(flags.method);
  o.use_cache = !flags.no_cache;
  o.cache_dir = flags.cache_dir;
  o.threads = flags.threads;
  o.progress = stderr_progress(task);
  return o;
}

void add_placement_flags(CLI::App& cmd, select::AnswerOptions& answer, std::string& from) {
  from = select::to_string(answer.placement_from);
  cmd.add_option("--placement-weight", answer.placement_weight,
                 "share: weight w of the placement prior, q + w |x - p|^2 / s^2 (0 = off)")
      ->capture_default_str();
  cmd.add_option("--placement-floor", answer.placement_floor,
                 "share: s^2 is the painted radius squared plus this squared (normalized units)")
      ->capture_default_str();
  cmd.add_option("--placement-cap", answer.placement_cap,
                 "share: no vertex pays more than at this distance from the placement (normalized units; 0 = no cap)")
      ->capture_default_str();
  cmd.add_option("--placement-from", from,
                 "share: the placement carried as the mesh's centroid (mesh) or relative to its part (part)")
      ->capture_default_str();
}

void apply_placement_flags(select::AnswerOptions& answer, const std::string& from) {
  answer.placement_from = select::parse_placement_from(from);
  if (!(answer.placement_weight >= 0.0)) throw InputError("--placement-weight must be 0 or more");
  if (!(answer.placement_floor >= 0.0)) throw InputError("--placement-floor must be 0 or more");
  if (!(answer.placement_cap >= 0.0)) throw InputError("--placement-cap must be 0 or more");
}

void warn_about_entries(const semantic::Database& db) {
  // Escaped: a message may quote bytes of a broken file, and each warning must stay one line.
  for (const auto& why : db.skipped()) std::cerr << "warning: skipped " << escape_text(why) << "\n";
  for (const auto& e : db.entries()) {
    if (!e.error.empty()) {
      std::cerr << "warning: skipped " << escape_text(e.error) << "\n";
    } else if (!e.labeled()) {
      std::cerr << "warning: " << escape_text(e.path.string())
                << " has no labels: listed as unlabeled, skipped by queries\n";
    }
  }
}

void warn_about_store_entries(const semantic::Store& store) {
  for (const auto& why : store.skipped()) std::cerr << "warning: skipped " << escape_text(why) << "\n";
  for (const auto& e : store.entries()) {
    if (!e.mesh) {
      std::cerr << "warning: " << escape_text(e.path.string()) << " is not indexed yet: skipped by queries\n";
    } else if (e.mesh->status == semantic::StoredMesh::Broken) {
      std::cerr << "warning: skipped " << escape_text(e.mesh->message) << "\n";
    } else if (!e.mesh->labeled()) {
      std::cerr << "warning: " << escape_text(e.path.string())
                << " has no labels: listed as unlabeled, skipped by queries\n";
    }
  }
}

std::vector<std::string> entry_categories(const semantic::Database& db, const std::string& dir,
                                          const std::vector<std::string>& only) {
  namespace fs = std::filesystem;
  std::vector<std::string> out;
  for (const auto& e : db.entries()) {
    const auto rel = fs::relative(e.path.parent_path(), dir).string();
    std::string g = rel == "." ? fs::path(dir).filename().string() : rel;
    if (!only.empty() && std::find(only.begin(), only.end(), g) == only.end()) g.clear();
    out.push_back(g);
  }
  return out;
}

}  // namespace graft::cli
