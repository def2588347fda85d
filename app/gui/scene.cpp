#include "app/gui/scene.hpp"

#include <algorithm>
#include <cmath>

#include "app/gui/layout.hpp"
#include "app/scene/render_mesh.hpp"
#include "render/palette.hpp"

namespace graft::gui {
namespace {

constexpr render::Rgba8 kBrushPreview{255, 210, 40, 150};
constexpr float kFrameMargin = 1.15f;  // how much room the framed mesh leaves around itself

}  // namespace

Scene::Scene(const Session& session, const Settings& view, const UiState& ui, render::Renderer& renderer,
             const RenderSurface& surface, std::function<void(const std::string&)> on_error)
    : session_(session), view_(view), ui_(ui), renderer_(renderer), surface_(surface), on_error_(std::move(on_error)) {}

Scene::~Scene() = default;

void Scene::sync() {
  draw_.shading = view_.flat ? render::Shading::flat : render::Shading::smooth;
  draw_.wireframe = view_.wireframe;
  if (!session_.has_mesh()) {
    source_.reset();
    return;
  }
  sync_source();
  sync_overlay();
  sync_heat();
  sync_target();
}

void Scene::sync_source() {
  const auto mesh = session_.mesh_ptr();
  if (source_ && source_mesh_ == mesh && source_up_ == view_.up_axis && source_labels_ == view_.labels) return;
  scene::RenderMeshOptions o;
  o.label_colors = view_.labels;
  o.up = kUpAxes[view_.up_axis];
  source_ = std::make_unique<render::DrawableMesh>(scene::render_mesh_data(*mesh, o));
  // A first mesh, or a turned one, is framed afresh; a new state of the same (an edit) is not.
  const bool fresh = source_mesh_ == nullptr || source_up_ != view_.up_axis;
  source_mesh_ = mesh;
  source_up_ = view_.up_axis;
  source_labels_ = view_.labels;
  overlay_revision_.reset();
  heat_key_ = -2;
  if (fresh) reset_camera(render::View::iso);
}

// The selection (a stroke's too, while it runs) plus the brush preview under the cursor.
void Scene::sync_overlay() {
  if (overlay_revision_ == session_.revision() && overlay_brush_ == ui_.brush_preview) return;
  auto overlay = scene::selection_overlay(session_.mesh().num_vertices(), session_.live_selection());
  for (int v : ui_.brush_preview) {
    auto& o = overlay[static_cast<std::size_t>(v)];
    if (o[3] == 0) o = kBrushPreview;
  }
  source_->set_overlay(overlay);
  overlay_revision_ = session_.revision();
  overlay_brush_ = ui_.brush_preview;
}

void Scene::sync_heat() {
  if (ui_.heat_dim == heat_key_) return;
  heat_key_ = ui_.heat_dim;
  std::vector<float> scalar;
  if (ui_.heat_dim >= 0) {
    try {
      const auto snap = session_.database().snapshot();
      const auto* index = snap ? snap->index.get() : nullptr;
      const auto* e = snap ? snap->find(session_.mesh_path()) : nullptr;
      if (e && e->labeled() && ui_.heat_dim < index->dims()) {
        const auto& d = index->descriptor(static_cast<int>(e - index->database().entries().data()));
        scalar.resize(static_cast<std::size_t>(d.rows()));
        for (int v = 0; v < d.rows(); ++v) {
          const double x = d(v, ui_.heat_dim);
          scalar[static_cast<std::size_t>(v)] = std::isfinite(x) ? float(x) : 0.0f;
        }
      }
    } catch (const std::exception& e) {
      on_error_(e.what());
    }
  }
  source_->set_scalar(scalar);
  draw_.color_mode = scalar.empty() ? render::ColorMode::colors : render::ColorMode::scalar;
}

// The picked result's mesh with its region, or the swap preview, beside the source.
void Scene::sync_target() {
  const auto& results = session_.results();
  const bool want = session_.swap_preview() || (results && session_.picked() >= 0);
  const bool had_target = target_ != nullptr;
  if (!want) {
    target_.reset();
    target_key_.reset();
    if (had_target) {
      // Back to the whole view: the camera from before the split, so undo looks the same.
      if (saved_camera_) {
        camera_ = *saved_camera_;
      } else {
        reframe_source();
      }
      saved_camera_.reset();
    }
    return;
  }
  const std::array<std::uint64_t, 3> key = {session_.answer_revision(), std::uint64_t(view_.up_axis),
                                            std::uint64_t(view_.labels)};
  if (target_key_ == key) return;  // also after a failed build: not retried every frame
  target_key_ = key;
  scene::RenderMeshOptions o;
  o.label_colors = view_.labels;
  o.up = kUpAxes[view_.up_axis];
  try {
    if (session_.swap_preview()) {
      target_ = std::make_unique<render::DrawableMesh>(scene::render_mesh_data(session_.swap_preview()->mesh, o));
    } else {
      const auto& hit = results->hits[static_cast<std::size_t>(session_.picked())];
      const auto& entry = session_.database().database()->entries().at(static_cast<std::size_t>(hit.entry));
      target_ = std::make_unique<render::DrawableMesh>(scene::render_mesh_data(*entry.mesh, o));
      std::vector<render::Rgba8> overlay(static_cast<std::size_t>(entry.mesh->num_vertices()),
                                         render::Rgba8{0, 0, 0, 0});
      for (int v : hit.vertices) overlay[static_cast<std::size_t>(v)] = render::kRetrievedOverlay;
      target_->set_overlay(overlay);
    }
    target_camera_ = render::OrbitCamera();
    target_camera_.yaw = camera_.yaw;
    target_camera_.pitch = camera_.pitch;
    const Rect r = view_rect();
    target_camera_.frame_points(target_->positions(), (r.w * 0.5f) / r.h, kFrameMargin);
    if (!had_target) {
      saved_camera_ = camera_;
      reframe_source();
    }
  } catch (const std::exception& e) {
    target_.reset();
    on_error_(e.what());
  }
}

// Keeps the view direction, frames the source for its (new) part of the view.
void Scene::reframe_source() {
  if (!source_) return;
  const Rect r = source_rect();
  camera_.frame_points(source_->positions(), r.w / r.h, kFrameMargin);
}

void Scene::reset_camera(render::View view) {
  camera_ = render::OrbitCamera();
  camera_.set_view(view);
  sync();
  const Rect r = view_rect();
  if (source_) camera_.frame_points(source_->positions(), (target_ ? r.w * 0.5f : r.w) / r.h, kFrameMargin);
  target_key_.reset();
  saved_camera_.reset();
}

Rect Scene::view_rect() const {
  int ww = 0, wh = 0;
  surface_.window_size(ww, wh);
  return {kPanelWidth, 0.0f, std::max(1.0f, static_cast<float>(ww) - kPanelWidth - kRightWidth),
          std::max(1.0f, static_cast<float>(wh) - kStatusHeight)};
}

Rect Scene::source_rect() const {
  Rect r = view_rect();
  if (target_) r.w *= 0.5f;
  return r;
}

std::optional<select::SurfacePoint> Scene::pick(float mx, float my) {
  if (!source_) return std::nullopt;
  const Rect v = source_rect();
  if (!v.contains(mx, my)) return std::nullopt;
  int fw = 0, fh = 0, ww = 0, wh = 0;
  surface_.framebuffer_size(fw, fh);
  surface_.window_size(ww, wh);
  const float sx = static_cast<float>(fw) / static_cast<float>(std::max(ww, 1));
  const float sy = static_cast<float>(fh) / static_cast<float>(std::max(wh, 1));
  const render::PickResult pick =
      renderer_.pick(*source_, camera_, int(v.w * sx), int(v.h * sy), int((mx - v.x) * sx), int((my - v.y) * sy));
  if (!pick.hit) return std::nullopt;
  select::SurfacePoint p;
  p.face = pick.face;
  p.bary = Vec3(pick.barycentric.x, pick.barycentric.y, pick.barycentric.z);
  return p;
}

render::Viewport Scene::draw(GLuint fbo, int fw, int fh, float sx, float sy) {
  const Rect v = view_rect();
  render::Viewport vp;
  vp.x = static_cast<int>(v.x * sx);
  vp.y = static_cast<int>(kStatusHeight * sy);
  vp.width = std::max(1, static_cast<int>(v.w * sx));
  vp.height = std::max(1, static_cast<int>(v.h * sy));
  // The 3D view is drawn only when something in it changed since the last frame; a frame
  // that changes nothing in it (the UI alone moved) copies the picture kept from before.
  const std::vector<double> key = view_key(vp);
  const bool still = key == view_key_;
  view_key_ = key;
  const std::vector<render::Viewport> view_rects = {vp};
  if (!(still && view_cache_.restore(fbo, fw, fh, view_rects))) {
    view_cache_.drop();
    draw_meshes(vp, fbo, fw, fh);
    // Unchanged for two frames running (not while orbiting or painting): keep the picture.
    if (still) view_cache_.store(fbo, fw, fh, view_rects);
  }
  return vp;
}

// Everything that decides the 3D view's picture, as numbers.
std::vector<double> Scene::view_key(const render::Viewport& vp) const {
  std::vector<double> k = {double(vp.x),
                           double(vp.y),
                           double(vp.width),
                           double(vp.height),
                           source_ ? double(source_->revision()) : 0.0,
                           target_ ? double(target_->revision()) : 0.0};
  auto add_camera = [&](const render::OrbitCamera& c) {
    k.insert(k.end(), {c.target.x, c.target.y, c.target.z, c.distance, c.yaw, c.pitch, c.fov_y, c.scene_radius});
  };
  add_camera(camera_);
  if (target_) add_camera(target_camera_);
  const render::DrawOptions& o = draw_;
  k.insert(k.end(), {double(o.shading), double(o.color_mode), double(o.show_overlay), double(o.wireframe),
                     double(o.wire_width), double(o.background), double(o.scalar_range.has_value()),
                     o.scalar_range ? o.scalar_range->x : 0.0, o.scalar_range ? o.scalar_range->y : 0.0});
  for (const render::Rgb8& c : {o.base_color, o.wire_color, renderer_.background_top, renderer_.background_bottom}) {
    k.insert(k.end(), {double(c[0]), double(c[1]), double(c[2])});
  }
  return k;
}

void Scene::draw_meshes(const render::Viewport& vp, GLuint fbo, int fw, int fh) {
  try {
    // The gradient behind the meshes changes only with the viewport, so it is drawn once and
    // then copied in first (drawn, it costs llvmpipe a fixed share of every frame, even
    // where the mesh covers it: docs/RENDER.md); the meshes then go over it.
    bool background = draw_.background;
    if (background) {
      const std::vector<render::Viewport> rects = {vp};
      const std::array<int, 6> colors = {renderer_.background_top[0],    renderer_.background_top[1],
                                         renderer_.background_top[2],    renderer_.background_bottom[0],
                                         renderer_.background_bottom[1], renderer_.background_bottom[2]};
      if (colors != background_colors_ || !background_cache_.restore(fbo, fw, fh, rects)) {
        renderer_.draw_background(vp);
        background_cache_.store(fbo, fw, fh, rects);
        background_colors_ = colors;
      }
      background = false;
    }
    if (source_ && target_) {
      render::Viewport left = vp, right = vp;
      left.width = vp.width / 2;
      right.x = vp.x + left.width;
      right.width = vp.width - left.width;
      // The whole frame's depth was cleared above, and the two views do not overlap.
      render::DrawOptions o = draw_;
      o.clear_depth = false;
      o.background = background;
      renderer_.draw(*source_, camera_, left, o);
      o.color_mode = render::ColorMode::colors;
      renderer_.draw(*target_, target_camera_, right, o);
    } else if (source_) {
      render::DrawOptions o = draw_;
      o.clear_depth = false;  // the whole frame's depth was cleared above
      o.background = background;
      renderer_.draw(*source_, camera_, vp, o);
    } else if (background) {
      renderer_.draw_background(vp);
    }
  } catch (const std::exception& e) {
    on_error_(e.what());
    view_key_.clear();  // drawn again next frame
  }
}

}  // namespace graft::gui
