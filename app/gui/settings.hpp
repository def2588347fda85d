#pragma once
// What the application remembers between runs: the database, the window's place and size, the
// view toggles, the brush and the swap parameters. A JSON file in the user's config folder,
// written atomically on exit; a missing or broken file means the defaults (and a warning).
#include <filesystem>
#include <string>

namespace graft::gui {

struct Settings {
  std::string database;           // last database folder opened ("" = the built-in one)
  int window_x = -1, window_y = -1;  // -1: wherever the window manager puts it
  int window_width = 1280, window_height = 800;
  double brush_fraction = 0.04;   // brush radius / bounding box diagonal of the mesh
  int up_axis = 0;                // index into the Up axis combo (y, z, x)
  bool flat = false, wireframe = false, labels = true;
  double elasticity = 0.5;        // the swap panel's sliders
  int iterations = 10;
  double overlap = 0.3;
  double answer_scale = 1.0;      // the results' precise - loose slider (select::AnswerOptions::scale)
};

// $GRAFT_CONFIG_DIR, else $XDG_CONFIG_HOME/graft, else ~/.config/graft; then settings.json.
std::filesystem::path settings_path();

// The defaults when the file is missing; when it cannot be parsed, the defaults and `warning`
// says why (the broken file is left for the user: it is replaced only by the next save).
Settings load_settings(const std::filesystem::path& path, std::string* warning = nullptr);

// Atomic (write to a temporary, then rename); throws InputError when the folder cannot be made.
void save_settings(const std::filesystem::path& path, const Settings& settings);

}  // namespace graft::gui
