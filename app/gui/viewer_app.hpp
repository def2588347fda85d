#pragma once
// The desktop application: a GLFW window with Dear ImGui panels around the 3D view.
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "app/gui/settings.hpp"

namespace graft::gui {

struct GuiOptions {
  std::filesystem::path database;    // folder listed in the left panel
  std::filesystem::path mesh;        // shown at start (empty: the database's first labeled mesh)
  bool exact = true;                 // exact descriptors after the heat ones (false: heat only)
  int quit_after_frames = 0;         // > 0: close by itself after this many frames (tests)
  std::filesystem::path screenshot;  // if set: the last frame is written there as PNG
  int width = kDefaultWindowWidth;   // window size in screen coordinates
  int height = kDefaultWindowHeight;
  std::filesystem::path replay;          // a script of high-level actions, one per line (CLI.md)
  std::filesystem::path screenshot_dir;  // where the script's `screenshot NAME` goes (default .)
  bool headless = false;                 // render through OSMesa, no window (needs replay)
  std::filesystem::path session_out;     // written when the window closes (tests)
  bool remember = false;                 // read settings at start, write them on exit (settings.hpp)
  bool database_given = false;           // --db was given: it wins over the remembered one
  bool size_given = false;               // --size / --height were given
};

// Opens the window and runs until it is closed. Returns the exit code. Throws
// std::runtime_error("cannot open a window (no display): ...") when there is no display.
int run_gui(const GuiOptions& options);

// Headless, for benchmarks: opens the application and hands `time_it` a function that draws one
// frame (UI and 3D view) and waits for it to be finished. With `orbit_radians_per_frame`, each
// frame first turns the camera by that much, as dragging in the view does.
void bench_frames(const GuiOptions& options, const std::function<void(const std::function<void()>& frame)>& time_it,
                  float orbit_radians_per_frame = 0.0f);

// Headless, for benchmarks: the window opened on `options.database` (indexed in the background as
// in the window, no replay hold), then `frames` frames drawn while the indexing goes on.
struct IndexingFrames {
  double first_frame_ms = 0.0;  // from the start to the first frame drawn (the scan, the first mesh)
  bool mesh_in_first_frame = false;
  std::vector<double> frame_ms;  // each later frame, glFinish included
  int indexed = 0, total = 0;    // meshes in the index snapshot after the last frame, of the folder's
  double indexed_seconds = 0.0;  // when the last snapshot came (0: it did not within the frames)
};
IndexingFrames bench_indexing_frames(const GuiOptions& options, int frames);

}  // namespace graft::gui
