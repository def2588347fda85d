#pragma once
// Options shared by `graft reeb`, `graft match` and `graft eval structure`.
#include <CLI/CLI.hpp>
#include <string>

#include "core/structure/cache.hpp"
#include "core/structure/match.hpp"

namespace graft::cli {

struct ReebFlags {
  std::string function = "geodesic";  // centroid | geodesic
  structure::ReebOptions options;
  std::string cache_dir;  // empty: the descriptor cache's folder
  bool no_cache = false;
  structure::ReebOptions resolve() const;  // options with the parsed function
  structure::GraphCacheUse cache() const;
  // The graph through the disk cache (core/structure/cache.hpp); `from_cache` says whether it was stored.
  structure::ReebGraph graph(const Mesh& mesh, bool* from_cache = nullptr) const;
};
void add_reeb_flags(CLI::App& cmd, ReebFlags& flags);

// --geometry-only, the weights of d and --max-cost.
void add_match_flags(CLI::App& cmd, structure::MatchOptions& options);
// --refine-reach: how far transferred label borders may move to a crease.
void add_refine_flags(CLI::App& cmd, structure::RefineOptions& options);

}  // namespace graft::cli
