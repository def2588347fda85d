#pragma once
// Subcommands register themselves, one file per subcommand under app/cli/, so adding one
// touches no shared file:
//
//   static graft::cli::Registration reg{"index", "computes and caches every descriptor",
//       [](CLI::App& cmd) { auto opts = ...; cmd.add_option(...); return [opts] { ...; return 0; }; }};
//
// The setup function declares the options and returns the action to run when the subcommand
// is chosen. Actions return the exit code; they throw graft::InputError for bad input, which
// main() turns into `error: ...` and exit 1.
#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace graft::cli {

using Action = std::function<int()>;
using Setup = std::function<Action(CLI::App&)>;

struct Command {
  std::string name;
  std::string description;
  Setup setup;
};

std::vector<Command>& registry();

struct Registration {
  Registration(std::string name, std::string description, Setup setup) {
    registry().push_back({std::move(name), std::move(description), std::move(setup)});
  }
};

// Paths the build compiled in, overridable by environment (GRAFT_DEFAULT_DB).
std::string default_database_dir();

}  // namespace graft::cli
