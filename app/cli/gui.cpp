// `graft gui [--db DIR] [--mesh FILE]`: the desktop application (also what `graft` alone runs).
#include <cstdlib>
#include <memory>
#include <string>

#include "app/cli/command.hpp"
#include "app/gui/viewer_app.hpp"

namespace graft::cli {
namespace {

struct GuiArgs {
  std::string db;
  std::string mesh;
  int quit_after_frames = 0;
  std::string screenshot;
};

const Registration reg{"gui", "the desktop application (also the default)", [](CLI::App& cmd) {
                         auto a = std::make_shared<GuiArgs>();
                         cmd.add_option("--db", a->db, "database folder listed on the left (default: the built-in one)");
                         cmd.add_option("--mesh", a->mesh, "a mesh to show at start");
                         cmd.add_option("--quit-after-frames", a->quit_after_frames,
                                        "close by itself after N frames (scripts and tests; "
                                        "also GRAFT_GUI_QUIT_AFTER_FRAMES)")
                             ->check(CLI::NonNegativeNumber);
                         cmd.add_option("--screenshot", a->screenshot,
                                        "with --quit-after-frames: write the last frame to this PNG");
                         return [a] {
                           gui::GuiOptions options;
                           options.database = a->db.empty() ? default_database_dir() : a->db;
                           options.mesh = a->mesh;
                           options.quit_after_frames = a->quit_after_frames;
                           if (options.quit_after_frames == 0) {
                             if (const char* env = std::getenv("GRAFT_GUI_QUIT_AFTER_FRAMES"); env && *env) {
                               options.quit_after_frames = std::max(0, std::atoi(env));
                             }
                           }
                           options.screenshot = a->screenshot;
                           return gui::run_gui(options);
                         };
                       }};

}  // namespace
}  // namespace graft::cli
