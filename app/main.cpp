// The `graft` executable: one front door for the desktop application and every subcommand.
#include <nlohmann/json.hpp>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <new>
#include <iostream>
#include <map>

#include "app/cli/command.hpp"
#include "core/util/error.hpp"
#include "core/util/text.hpp"

namespace graft::cli {

std::vector<Command>& registry() {
  static std::vector<Command> commands;
  return commands;
}

std::string default_database_dir() {
  if (const char* env = std::getenv("GRAFT_DEFAULT_DB"); env && *env) return env;
  return GRAFT_DEFAULT_DB;
}

}  // namespace graft::cli

namespace {

// The command line parsed and the chosen command run; main() turns what it throws into one line.
int run_graft(int argc, char** argv) {
  using namespace graft::cli;
  // spdlog's default logger writes to stdout, where machine output goes (`--json` defaults to
  // stdout): a warning there would corrupt the JSON a script reads. CLI.md keeps stdout for results.
  spdlog::set_default_logger(spdlog::stderr_color_mt("graft"));
  spdlog::set_pattern("%^%l%$: %v");
  spdlog::set_level(spdlog::level::warn);
  if (const char* lvl = std::getenv("GRAFT_LOG"); lvl) spdlog::set_level(spdlog::level::from_str(lvl));

  CLI::App app{"Graft: example-based mesh modeling by semantic correspondence"};
  app.set_version_flag("--version", std::string(GRAFT_VERSION));
  app.require_subcommand(0, 1);

  auto& commands = registry();
  std::sort(commands.begin(), commands.end(), [](const Command& a, const Command& b) { return a.name < b.name; });
  std::map<CLI::App*, Action> actions;
  for (const auto& command : commands) {
    CLI::App* sub = app.add_subcommand(command.name, command.description);
    actions[sub] = command.setup(*sub);
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }

  for (auto& [sub, action] : actions) {
    if (sub->parsed()) return action();
  }
  // No subcommand: the desktop application on the default database.
  for (auto& [sub, action] : actions) {
    if (sub->get_name() == "gui") return action();
  }
  std::cerr << "error: this build has no desktop application\n";
  return 1;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run_graft(argc, argv);
  } catch (const graft::InputError& e) {
    // Escaped: messages quote file content, and the error must stay one line of UTF-8.
    std::cerr << "error: " << graft::escape_text(e.what()) << "\n";
    return 1;
  } catch (const std::bad_alloc&) {
    // Readers size what they allocate by the file; this is a net, without the library's text.
    std::cerr << "error: out of memory\n";
    return 1;
  } catch (const nlohmann::json::exception& e) {
    // Readers check their JSON and the writers escape what they echo; this is a net for a writer
    // that does not, without the library's "[json.exception...]" text.
    std::cerr << "error: "
              << (e.id == 316 ? "a file name or text to write as JSON is not valid UTF-8"
                              : "a JSON file has an unexpected structure")
              << "\n";
    return 1;
  } catch (const std::filesystem::filesystem_error& e) {
    std::cerr << "error: " << graft::escape_text(e.path1().string()) << ": " << e.code().message() << "\n";
    return 1;
  } catch (const std::exception& e) {
    std::cerr << "error: " << graft::escape_text(e.what()) << "\n";
    return 1;
  }
}
