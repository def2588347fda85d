// `graft gui [--db DIR] [--mesh FILE]`: the desktop application (also what `graft` alone runs).
#include <cstdlib>
#include <memory>
#include <string>

#include "app/cli/command.hpp"
#include "app/cli/options.hpp"
#include "app/gui/replay_script.hpp"
#include "app/gui/settings.hpp"
#include "app/gui/viewer_app.hpp"

namespace graft::cli::gui_command {
namespace {

struct GuiArgs {
  std::string db;
  std::string mesh;
  int quit_after_frames = 0;
  std::string screenshot;
  std::string replay, screenshot_dir, session_out;
  std::string method = "exact";
  bool headless = false, no_settings = false;
  int width = gui::kDefaultWindowWidth, height = gui::kDefaultWindowHeight;
};

const Registration reg{
    "gui", "the desktop application (also the default)", [](CLI::App& cmd) {
      auto a = std::make_shared<GuiArgs>();
      cmd.add_option("--db", a->db, "database folder listed on the left (default: the built-in one)");
      cmd.add_option("--mesh", a->mesh, "a mesh to show at start (default: the database's first labeled one)");
      cmd.add_option("--method", a->method,
                     "the database's descriptors: exact (the fast heat ones answer until the exact ones are all "
                     "there) or heat")
          ->capture_default_str();
      cmd.add_option("--quit-after-frames", a->quit_after_frames,
                     "close by itself after N frames (scripts and tests; "
                     "also GRAFT_GUI_QUIT_AFTER_FRAMES)")
          ->check(CLI::NonNegativeNumber);
      cmd.add_option("--screenshot", a->screenshot, "with --quit-after-frames: write the last frame to this PNG");
      cmd.add_option("--replay", a->replay,
                     "run a script of actions (open, drop, view, paint, stroke, query, pick_result, "
                     "swap, accept, label, relabel, undo, redo, screenshot, panels, save_session, quit), then exit");
      cmd.add_option("--screenshot-dir", a->screenshot_dir, "where `screenshot NAME` writes");
      cmd.add_flag("--headless", a->headless, "with --replay: render through OSMesa, no window");
      cmd.add_option("--save-session", a->session_out, "write the session here on exit");
      auto* size = cmd.add_option("--size", a->width, "window width (default " + std::to_string(a->width) + ")");
      auto* height = cmd.add_option("--height", a->height, "window height (default " + std::to_string(a->height) + ")");
      cmd.add_flag("--no-settings", a->no_settings,
                   "neither read nor write the remembered settings (window, database, brush, view)");
      return [a, size, height] {
        // A script that cannot be read (a folder, a FIFO) fails before any
        // window or database is opened.
        if (!a->replay.empty()) gui::read_replay_script(a->replay);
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
        options.replay = a->replay;
        options.screenshot_dir = a->screenshot_dir;
        options.headless = a->headless;
        options.session_out = a->session_out;
        options.exact = parse_method(a->method) == geodesic::Method::Exact;
        options.width = a->width;
        options.height = a->height;
        options.database_given = !a->db.empty();
        options.size_given = size->count() > 0 || height->count() > 0;
        options.remember = !a->no_settings && a->replay.empty() && !a->headless;
        return gui::run_gui(options);
      };
    }};

}  // namespace
}  // namespace graft::cli::gui_command
