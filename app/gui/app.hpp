#pragma once
// The desktop application: the session, what the window remembers, the scene and the panels,
// tied together frame by frame. The panels (app/gui/panels/), the input handling (input.hpp)
// and the replay actions (replay_actions.cpp) draw from it and call its actions; each action
// reports what happened on the status bar.
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "app/gui/database_scan.hpp"
#include "app/gui/input.hpp"
#include "app/gui/scene.hpp"
#include "app/gui/session.hpp"
#include "app/gui/settings.hpp"
#include "app/gui/thumbnails.hpp"
#include "app/gui/ui_state.hpp"
#include "app/gui/viewer_app.hpp"
#include "app/gui/window.hpp"
#include "render/gl.hpp"
#include "render/image.hpp"
#include "render/picture_cache.hpp"
#include "render/renderer.hpp"

namespace graft::gui {

// The status bar's line (also echoed to stderr).
struct Status {
  std::string text;
  bool error = false;
};

class App {
 public:
  // `settings`: what the last run remembered (the defaults without --remember).
  App(RenderSurface surface, const GuiOptions& options, const Settings& settings = {});
  ~App();
  App(const App&) = delete;
  App& operator=(const App&) = delete;

  int run();                               // until the window closes, or the replay script ends
  void frame(float orbit_radians = 0.0f);  // one frame (benchmarks); turns the camera first
  render::Image read_frame();

  // ------------------------------------------------------------ actions
  // Each reports on the status bar (errors too, unless it says it throws).
  void set_status(const std::string& raw, bool error);
  void open(const fs::path& path);
  void rescan();        // the database field's folder
  void handle_drops();  // a dropped folder becomes the database; a dropped mesh file is opened
  void after_stroke();  // queries in the window; scripts ask with `query`
  void query_now();
  bool undo();
  bool redo();
  void compute_swap();             // synchronous (scripts): the preview is there when it returns
  SwapParams swap_params() const;  // the panel's values and the preview's twist, tilt and scale
  // The preview's twist, tilt and scale set (the previous ones kept for undo_adjustment) and
  // the swap run again with them; `wait`: synchronously (scripts).
  void adjust_swap(double twist_deg, double tilt_deg, double scale, bool wait);
  void undo_adjustment();
  void start_swap();  // the Swap button: on a worker, draw_frame() collects it
  void report_swap();
  void start_labeling(const std::string& model);
  void report_labeling();
  void relabel(const std::string& name);
  // "Label from this mesh" (the picked result's, through the structural matching; panels/structure_panel.cpp).
  void start_label_from();
  void report_label_from();
  void export_mesh();  // to ui.export_path
  void save_session(const fs::path& file);
  void save_screenshot(const fs::path& path) { render::write_png(read_frame(), path); }
  void remember_settings();  // what the next run starts with

  // The surface point under window point (x, y) of the open mesh; sets ui.hover_face.
  std::optional<select::SurfacePoint> pick_at(float x, float y);
  // The thumbnail texture of a mesh (with `region` in the retrieved color), 0 until rendered.
  GLuint thumbnail(const std::string& key, std::shared_ptr<const Mesh> mesh, const std::vector<int>* region);
  void draw_frames(int n);  // n whole frames, as the window would (scripts)

  // The rows of the results browser and of the history as the panels show them, and all the
  // panels' text as JSON (the replay's `panels` writes it: the golden images cannot tell a
  // changed line of text).
  static std::string result_row(std::size_t i, const QueryOutcome::Hit& h);
  std::string history_row(std::size_t i) const;
  // "answers over 812 of 2,668 meshes, indexing..." for results over a part of the database, else empty.
  static std::string answers_over(const QueryOutcome& r);
  nlohmann::json panel_text() const;

  // ------------------------------------------------------------ state
  const RenderSurface surface;
  const GuiOptions options;
  Settings settings;  // live: the panels edit the view, brush and swap values in place
  Session session;
  UiState ui;
  DatabaseScan scan;
  Status status;
  InputQueue input;
  DragState drag;
  std::unique_ptr<render::Renderer> renderer;
  std::unique_ptr<Scene> scene;
  std::unique_ptr<Thumbnails> thumbs;

 private:
  int run_replay();  // replay_actions.cpp
  void draw_frame();
  void collect_jobs();
  void new_frame();
  void draw_panels();
  void draw_ui(const Rect& view, const render::Viewport& vp, int fw, int fh, GLuint fbo);

  render::PictureCache ui_cache_;
  std::vector<unsigned char> ui_bytes_,
      last_ui_bytes_;                    // this and the last frame's ImGui draw lists
  std::optional<HistoryKey> autosaved_;  // the history --save-session last wrote
  int thumb_up_ = -1;                    // the up axis and label colors the thumbnails have
  bool thumb_labels_ = true;
  bool requery_ = false;  // a new index snapshot came: the results are asked again over it
};

}  // namespace graft::gui
