#pragma once
// `graft eval transfer --db DIR [--json FILE]`: the swap benchmark of METHOD §5.
#include <CLI/CLI.hpp>
#include <memory>

namespace graft::cli::eval_transfer {

// Declares the `transfer` subcommand of `eval` on `eval`; the returned action runs it when it
// was the one parsed (`sub` receives it for that test).
std::function<int()> add_subcommand(CLI::App& eval, CLI::App*& sub);

}  // namespace graft::cli::eval_transfer
