#pragma once
// What the application remembers between runs: the database, the window's place and size, the
// view toggles, the brush and the swap parameters. A JSON file in the user's config folder,
// written atomically on exit; a missing or broken file means the defaults (and a warning).
#include <filesystem>
#include <string>

namespace graft::gui {

// The window's size in screen coordinates when neither the command line nor the settings say.
inline constexpr int kDefaultWindowWidth = 1280, kDefaultWindowHeight = 800;
// The brush radius a newly opened mesh gets, as a share of its bounding box diagonal.
inline constexpr double kDefaultBrushFraction = 0.04;

// The results' precise - loose slider (select::AnswerOptions::scale): its range.
inline constexpr double kMinAnswerScale = 0.25, kMaxAnswerScale = 4.0;

// The soft ICP iterations a swap may run from the window (slider, settings file, replay); 0 skips
// the soft ICP, as `graft swap --iterations 0` does.
inline constexpr int kMaxSwapIterations = 50;

// The swap panel's sliders (transfer::SwapOptions), with what a first run starts from.
struct SwapParams {
  double elasticity = 0.5;  // soft ICP: support shrink per iteration, 0..1 (default 0.5)
  int iterations = 10;      // soft ICP iterations (default 10)
  double overlap = 0.3;     // the target region grows to (1 + overlap) times its area (default 0.3)
  // The user's correction of the new part around its rim (not remembered: it belongs to one swap).
  double twist_deg = 0.0;  // about the rim's normal
  double tilt_deg = 0.0;   // about the rim's longest in-plane axis
  double scale = 1.0;      // about the rim's centre
};

// Also the window's live state of these values: the panels edit it, and it is saved as it is.
struct Settings {
  std::string database;              // last database folder opened ("" = the built-in one)
  int window_x = -1, window_y = -1;  // -1: wherever the window manager puts it
  int window_width = kDefaultWindowWidth, window_height = kDefaultWindowHeight;
  double brush_fraction = kDefaultBrushFraction;  // brush radius / bounding box diagonal of the mesh
  int up_axis = 0;                                // index into the Up axis combo (y, z, x)
  bool flat = false, wireframe = false, labels = true;
  double elasticity = SwapParams{}.elasticity;  // the swap panel's sliders
  int iterations = SwapParams{}.iterations;
  double overlap = SwapParams{}.overlap;
  double answer_scale = 1.0;  // the results' precise - loose slider (select::AnswerOptions::scale)

  SwapParams swap_params() const { return {elasticity, iterations, overlap}; }
};

// $GRAFT_CONFIG_DIR, else $XDG_CONFIG_HOME/graft, else ~/.config/graft; then settings.json.
std::filesystem::path settings_path();

// The defaults when the file is missing; when it cannot be parsed, the defaults and `warning`
// says why (the broken file is left for the user: it is replaced only by the next save).
Settings load_settings(const std::filesystem::path& path, std::string* warning = nullptr);

// Atomic (write to a temporary, then rename); throws InputError when the folder cannot be made.
void save_settings(const std::filesystem::path& path, const Settings& settings);

}  // namespace graft::gui
