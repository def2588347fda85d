#pragma once
// Option parsing shared by subcommands: geodesic method, normalization, cache, threads.
#include <CLI/CLI.hpp>
#include <memory>
#include <string>

#include "core/semantic/database.hpp"
#include "core/semantic/store.hpp"

namespace graft::select {
struct AnswerOptions;
}

namespace graft::cli {

struct IndexingFlags {
  std::string method = "exact";  // exact | heat
  std::string cache_dir;         // empty: the user's cache folder
  bool no_cache = false;
  int threads = 0;
};

// Adds --method, --cache-dir, --no-cache, --threads to `cmd`.
void add_indexing_flags(CLI::App& cmd, IndexingFlags& flags);
geodesic::Method parse_method(const std::string& name);
// The database options the flags describe, with progress on stderr.
semantic::DatabaseOptions database_options(const IndexingFlags& flags, const std::string& task);

// Adds the placement prior's --placement-weight, --placement-floor, --placement-cap and
// --placement-from (into `from`) to `cmd`, defaults from `answer` (the product's).
void add_placement_flags(CLI::App& cmd, select::AnswerOptions& answer, std::string& from);
// Checks them (InputError naming the flag) and sets answer.placement_from from `from`.
void apply_placement_flags(select::AnswerOptions& answer, const std::string& from);

// Prints one `warning:` line per broken or unlabeled database entry on stderr.
void warn_about_entries(const semantic::Database& db);
// The same for the entries of a store.
void warn_about_store_entries(const semantic::Store& store);

// Each entry's category: its folder relative to the database folder `dir` (PSB: Human,
// FourLeg, ...; the folder's own name for meshes at its top). With `only` non-empty, entries of
// other categories get "" (left out).
std::vector<std::string> entry_categories(const semantic::Database& db, const std::string& dir,
                                          const std::vector<std::string>& only = {});

}  // namespace graft::cli
