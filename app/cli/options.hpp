#pragma once
// Option parsing shared by subcommands: geodesic method, normalization, cache, threads.
#include <CLI/CLI.hpp>
#include <memory>
#include <string>

#include "core/semantic/database.hpp"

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

}  // namespace graft::cli
