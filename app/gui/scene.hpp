#pragma once
// The 3D view: the open mesh and, beside it, the picked result's mesh or the swap preview, as
// GPU drawables with their cameras. The drawables follow the session by its revision counters
// (Session::revision, answer_revision) and the view choices; the picture is kept and copied
// back while nothing that decides it changed.
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "app/gui/session.hpp"
#include "app/gui/settings.hpp"
#include "app/gui/ui_state.hpp"
#include "app/gui/window.hpp"
#include "render/gl.hpp"
#include "render/picture_cache.hpp"
#include "render/renderer.hpp"

namespace graft::gui {

// A rectangle of the window in screen coordinates, y down.
struct Rect {
  float x = 0, y = 0, w = 1, h = 1;
  bool contains(float px, float py) const { return px >= x && py >= y && px < x + w && py < y + h; }
};

class Scene {
 public:
  // Reads the session, the view settings (up axis, labels, flat, wireframe) and the UI's heat
  // map and brush preview, all owned by the caller and outliving the scene; reports what fails
  // to draw through `on_error`.
  Scene(const Session& session, const Settings& view, const UiState& ui, render::Renderer& renderer,
        const RenderSurface& surface, std::function<void(const std::string&)> on_error);
  ~Scene();  // GL objects: needs the context current

  // Rebuilds what changed since the last call; call before a frame and after the UI's edits.
  void sync();
  // A fresh camera looking from `view`, framing the open mesh.
  void reset_camera(render::View view);
  // The heat map is read again (the database's index just arrived).
  void refresh_heat() { heat_key_ = -2; }

  Rect view_rect() const;    // between the panels, above the status bar
  Rect source_rect() const;  // the open mesh's part of it: all, or the left half beside a target
  // The surface point of the open mesh under window point (x, y), and its face; nothing off it.
  std::optional<select::SurfacePoint> pick(float x, float y);

  // Draws the 3D view into framebuffer `fbo` (fw x fh pixels, sx and sy of them per screen
  // unit) and returns where it went, in pixels. Copies the last picture when nothing changed.
  render::Viewport draw(GLuint fbo, int fw, int fh, float sx, float sy);

  render::OrbitCamera& camera() { return camera_; }
  const render::OrbitCamera& camera() const { return camera_; }
  // The picked result's (or the swap preview's) camera and part of the view; null without one.
  const render::OrbitCamera* target_camera() const { return target_ ? &target_camera_ : nullptr; }
  Rect target_rect() const {
    Rect r = source_rect();
    r.x += r.w;
    return r;
  }
  const render::DrawOptions& draw_options() const { return draw_; }

 private:
  void sync_source();
  void sync_overlay();
  void sync_heat();
  void sync_target();
  void reframe_source();
  std::vector<double> view_key(const render::Viewport& vp) const;
  void draw_meshes(const render::Viewport& vp, GLuint fbo, int fw, int fh);

  const Session& session_;
  const Settings& view_;
  const UiState& ui_;
  render::Renderer& renderer_;
  const RenderSurface& surface_;
  std::function<void(const std::string&)> on_error_;

  std::unique_ptr<render::DrawableMesh> source_, target_;
  // What source_ was built from; shared, so that a new mesh at a freed one's address differs.
  std::shared_ptr<const Mesh> source_mesh_;
  int source_up_ = -1;
  bool source_labels_ = true;
  // What the overlay shows: the session's revision and the brush preview it was drawn with.
  std::optional<std::uint64_t> overlay_revision_;
  std::vector<int> overlay_brush_;
  int heat_key_ = -2;  // the heat map's dimension shown (-2: to be read)
  // What target_ shows: the session's answer revision and the view it was built with.
  std::optional<std::array<std::uint64_t, 3>> target_key_;
  render::OrbitCamera camera_, target_camera_;
  std::optional<render::OrbitCamera> saved_camera_;  // the whole view's camera before the split
  render::DrawOptions draw_;

  render::PictureCache view_cache_, background_cache_;
  std::vector<double> view_key_;                                     // what the last frame's 3D view showed (view_key)
  std::array<int, 6> background_colors_ = {-1, -1, -1, -1, -1, -1};  // what background_cache_ holds
};

}  // namespace graft::gui
