#pragma once
// Options shared by `graft reeb`, `graft match` and `graft eval structure`.
#include <CLI/CLI.hpp>
#include <string>

#include "core/structure/match.hpp"

namespace graft::cli {

struct ReebFlags {
  std::string function = "geodesic";  // centroid | geodesic
  structure::ReebOptions options;
  structure::ReebOptions resolve() const;  // options with the parsed function
};
void add_reeb_flags(CLI::App& cmd, ReebFlags& flags);

// --geometry-only, the weights of d and --max-cost.
void add_match_flags(CLI::App& cmd, structure::MatchOptions& options);

}  // namespace graft::cli
