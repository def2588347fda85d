#pragma once
// What the window's panels and input choose that is neither the session (app/gui/session.hpp)
// nor remembered between runs (app/gui/settings.hpp).
#include <array>
#include <filesystem>
#include <string>
#include <vector>

namespace graft::gui {

struct UiState {
  std::string database_text;         // the database field (rescanned on Enter)
  std::filesystem::path picker_dir;  // the folder the Browse... dialog lists
  int heat_dim = -1;                 // the descriptor dimension shown as a heat map (-1: off)
  bool show_graph = false;           // the Reeb graph drawn over the meshes (structure_overlay)
  bool erase_mode = false;           // E: left drag erases
  bool show_help = false;            // F1: the shortcuts window
  bool quit = false;                 // the replay's `quit`
  bool index_error_shown = false;    // the index's error went to the status bar once
  int hover_face = -1;               // the face under the cursor (-1: none)
  std::vector<int> brush_preview;    // the vertices the brush would paint under the cursor
  char label_model[512] = "";        // the labeling's model file (empty: learn)
  char export_path[512] = "graft_export.off";
  std::string relabel_choice;  // the label "Relabel painted as" gives
  int results_generation = 0;  // counts query results, to key their thumbnails
  // The swap preview's twist, tilt and scale, and the ones before each change (undo).
  double twist_deg = 0.0, tilt_deg = 0.0, part_scale = 1.0;
  std::vector<std::array<double, 3>> adjust_undo;
  std::array<double, 3> adjust_edit{0.0, 0.0, 1.0};  // the sliders while they are dragged
};

}  // namespace graft::gui
