#pragma once
// `graft query ... --mode structural`: the painted region's Reeb-graph nodes, matched on every
// mesh of the database; labels on neither side.
#include <string>

#include "core/structure/cache.hpp"

namespace graft::cli::query_structural {

// Runs the structural query and writes its JSON (stdout when `json` is empty). Returns the exit code.
int run(const std::string& db, const std::string& mesh, const std::string& selection, const std::string& json,
        const std::string& function, const structure::GraphCacheUse& cache);

}  // namespace graft::cli::query_structural
