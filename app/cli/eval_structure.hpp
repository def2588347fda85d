#pragma once
// `graft eval structure --db DIR [--json FILE]`: label transfer through the structural matching.
#include <CLI/CLI.hpp>
#include <functional>

namespace graft::cli::eval_structure {

// Declares the `structure` subcommand of `eval`; the returned action runs it (`sub` receives it).
std::function<int()> add_subcommand(CLI::App& eval, CLI::App*& sub);

}  // namespace graft::cli::eval_structure
