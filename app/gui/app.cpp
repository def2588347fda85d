#include "app/gui/app.hpp"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <imgui.h>

#include <algorithm>
#include <cfloat>
#include <cstdio>
#include <iostream>

#include "app/gui/layout.hpp"
#include "app/gui/panels/panels.hpp"
#include "app/scene/render_mesh.hpp"
#include "core/util/text.hpp"

namespace graft::gui {
namespace {

// Opens the folder's first labeled mesh that loads (else its first mesh), adding what it opened to
// `status_text`; nothing said when none loads.
void app_open_first(App& app, std::string& status_text) {
  int tried = 0;
  for (const bool labeled : {true, false}) {
    for (const DatabaseEntry& e : app.scan.entries) {
      if (e.labeled != labeled) continue;
      if (++tried > 8) return;  // a folder of broken files: the user picks one
      try {
        app.session.open(e.path);
      } catch (const std::exception&) {
        continue;  // not said: the mesh was not asked for, and the index reports broken files
      }
      app.scene->reset_camera(render::View::iso);
      status_text += "; showing " + e.path.filename().string();
      return;
    }
  }
}

}  // namespace

App::App(RenderSurface surface_, const GuiOptions& options_, const Settings& settings_)
    : surface(surface_), options(options_), settings(settings_) {
  renderer = std::make_unique<render::Renderer>();
  thumbs = std::make_unique<Thumbnails>(96);
  scene = std::make_unique<Scene>(session, settings, ui, *renderer, surface,
                                  [this](const std::string& what) { set_status(what, true); });
  input.attach(surface.window);
  session.brush_fraction = settings.brush_fraction;
  session.answer.scale = settings.answer_scale;
  ui.database_text = options.database.string();
  rescan();
  if (!options.mesh.empty()) open(options.mesh);
}

App::~App() {
  if (surface.window) glfwSetWindowUserPointer(surface.window, nullptr);
  // GL objects go while the context is still current, before the renderer they were made with.
  thumbs.reset();
  scene.reset();
  renderer.reset();
}

int App::run() {
  if (!options.replay.empty()) return run_replay();
  int frame = 0;
  while (!glfwWindowShouldClose(surface.window)) {
    if (options.quit_after_frames > 0 || session.database().running() || session.query_running() ||
        session.swap_running()) {
      glfwPollEvents();
    } else {
      glfwWaitEventsTimeout(1.0 / 30.0);  // idle without spinning; input wakes it at once
    }
    draw_frame();
    ++frame;
    const bool last = options.quit_after_frames > 0 && frame >= options.quit_after_frames;
    if (last && !options.screenshot.empty()) save_screenshot(options.screenshot);
    glfwSwapBuffers(surface.window);
    if (last) break;
  }
  if (!options.session_out.empty()) save_session(options.session_out);
  if (options.remember) remember_settings();
  return 0;
}

void App::remember_settings() {
  Settings s = settings;
  if (scan.error.empty()) s.database = fs::absolute(ui.database_text).lexically_normal().string();
  if (surface.window && !glfwGetWindowAttrib(surface.window, GLFW_ICONIFIED)) {
    glfwGetWindowPos(surface.window, &s.window_x, &s.window_y);
    glfwGetWindowSize(surface.window, &s.window_width, &s.window_height);
  }
  // The session owns these two while it runs (a new mesh resizes the brush from its fraction).
  if (session.has_mesh() && session.diagonal() > 0.0) s.brush_fraction = session.brush_radius / session.diagonal();
  s.answer_scale = session.answer.scale;
  try {
    save_settings(settings_path(), s);
  } catch (const std::exception& e) {
    std::cerr << "graft: warning: settings not saved: " << e.what() << std::endl;
  }
}

void App::frame(float orbit_radians) {
  if (orbit_radians != 0.0f) scene->camera().orbit(orbit_radians, 0.0f);
  draw_frame();
}

void App::draw_frames(int n) {
  for (int k = 0; k < n; ++k) {
    if (surface.window) glfwPollEvents();
    draw_frame();
    if (surface.window) glfwSwapBuffers(surface.window);
  }
}

// ------------------------------------------------------------ actions

void App::set_status(const std::string& raw, bool error) {
  std::string text = escape_text(raw);  // shown in the window and echoed: valid UTF-8, one line
  // The status bar, echoed to stderr (a terminal that started graft keeps the log; scripts wait
  // on it). In a replay the failing action reports its error itself (run_replay), as one line.
  if (text != status.text)
    std::cerr << (error && options.replay.empty() ? "graft: error: " : "graft: ") << text << std::endl;
  status.text = std::move(text);
  status.error = error;
}

void App::handle_drops() {
  for (const std::string& path : input.take_drops()) {
    std::error_code ec;
    if (fs::is_directory(path, ec)) {
      ui.database_text = path;
      rescan();
    } else if (fs::is_regular_file(path, ec)) {
      open(path);
    } else {
      set_status("dropped " + path + ": neither a folder nor a file", true);
    }
  }
}

void App::rescan() {
  scan = scan_database(ui.database_text);
  if (!scan.error.empty()) {
    set_status(scan.error, true);
    return;
  }
  std::string text = std::to_string(scan.entries.size()) + " meshes in " + ui.database_text;
  // What the folder holds but the database leaves out is said, not dropped in silence (a FIFO,
  // a dangling link, an unreadable folder); the database panel lists them all.
  if (!scan.skipped.empty())
    text += "; skipped " + std::to_string(scan.skipped.size()) + ": " + scan.skipped.front() +
            (scan.skipped.size() > 1 ? " (and more: see the database panel)" : "");
  if (scan.entries.empty()) return set_status(text, false);
  // A script's indexing holds at nothing indexed until the script waits for it (wait_index,
  // query), so that its screenshots do not depend on how far the worker got.
  semantic::DatabaseOptions o;
  o.method = options.exact ? geodesic::Method::Exact : geodesic::Method::Heat;
  session.start_index(ui.database_text, o, options.replay.empty() ? -1 : 0);
  // A mesh to work with at once, whatever the indexing has reached: the first labeled one that
  // loads (scripts open what they show).
  if (!session.has_mesh() && options.mesh.empty() && options.replay.empty()) app_open_first(*this, text);
  set_status(text, false);
}

void App::open(const fs::path& path) {
  try {
    session.open(path);
    scene->reset_camera(render::View::iso);
    const Mesh& m = session.mesh();
    std::string text = path.filename().string() + ": " + std::to_string(m.num_vertices()) + " vertices, " +
                       std::to_string(m.num_faces()) + " faces, " +
                       (m.has_labels() ? std::to_string(m.label_names().size()) + " labels" : std::string("unlabeled"));
    if (!m.warnings.empty()) text += "; warning: " + m.warnings.front();
    set_status(text, false);
  } catch (const std::exception& e) {
    set_status("cannot show " + path.string() + ": " + e.what(), true);
  }
}

// Fit + query in the background after each stroke (scripts ask with `query` instead, so that
// their screenshots do not depend on when the worker finishes).
void App::after_stroke() {
  if (!options.replay.empty()) return;
  query_now();
}

void App::query_now() {
  if (session.selection().empty() || !session.database().ready()) return;
  try {
    session.start_query();
  } catch (const std::exception& e) {
    set_status(e.what(), true);
  }
}

bool App::undo() {
  const std::string what = session.history().empty() ? "" : session.history().current().action;
  if (!session.undo()) return false;
  set_status("undid " + what, false);
  return true;
}

bool App::redo() {
  if (!session.redo()) return false;
  set_status("redid " + session.history().current().action, false);
  return true;
}

SwapParams App::swap_params() const {
  SwapParams p = settings.swap_params();
  p.twist_deg = ui.twist_deg;
  p.tilt_deg = ui.tilt_deg;
  p.scale = ui.part_scale;
  return p;
}

void App::adjust_swap(double twist_deg, double tilt_deg, double scale, bool wait) {
  ui.adjust_undo.push_back({ui.twist_deg, ui.tilt_deg, ui.part_scale});
  ui.twist_deg = twist_deg;
  ui.tilt_deg = tilt_deg;
  ui.part_scale = scale;
  ui.adjust_edit = {twist_deg, tilt_deg, scale};
  if (wait) {
    compute_swap();
  } else {
    start_swap();
  }
}

void App::undo_adjustment() {
  if (ui.adjust_undo.empty()) return;
  const auto last = ui.adjust_undo.back();
  ui.adjust_undo.pop_back();
  ui.twist_deg = last[0];
  ui.tilt_deg = last[1];
  ui.part_scale = last[2];
  ui.adjust_edit = last;
  start_swap();
}

void App::compute_swap() {
  try {
    session.compute_swap(swap_params());
    report_swap();
  } catch (const std::exception& e) {
    set_status(std::string("swap: ") + e.what(), true);
  }
}

void App::start_swap() {
  try {
    session.start_swap(swap_params());
    set_status("swapping...", false);
  } catch (const std::exception& e) {
    set_status(std::string("swap: ") + e.what(), true);
  }
}

void App::report_swap() {
  if (!session.swap_error().empty()) {
    set_status("swap: " + session.swap_error(), true);
  } else if (session.swap_preview()) {
    set_status("swap preview: " + std::to_string(session.swap_preview()->mesh.num_vertices()) + " vertices (" +
                   std::to_string(int(session.swap_ms())) + " ms); accept or cancel",
               false);
  }
}

void App::start_labeling(const std::string& model) {
  try {
    session.start_labeling(model);
    set_status("labeling " +
                   (session.mesh_path().empty() ? std::string("the mesh") : session.mesh_path().filename().string()) +
                   (model.empty() ? " from the database's labeled meshes" : " with " + model),
               false);
  } catch (const std::exception& e) {
    set_status(e.what(), true);
  }
}

void App::report_labeling() {
  if (!session.labeling_error().empty()) {
    set_status("labeling: " + session.labeling_error(), true);
    return;
  }
  set_status("labeled " + std::to_string(session.mesh().num_faces()) + " faces with " +
                 std::to_string(session.mesh().label_names().size()) + " labels",
             false);
}

void App::relabel(const std::string& name) {
  try {
    session.relabel_selection(name);
    set_status("relabeled the painted faces as " + name, false);
  } catch (const std::exception& e) {
    set_status(e.what(), true);
  }
}

void App::export_mesh() {
  try {
    session.export_mesh(ui.export_path);
    set_status(std::string("exported ") + ui.export_path, false);
  } catch (const std::exception& e) {
    set_status(e.what(), true);
  }
}

void App::save_session(const fs::path& file) {
  try {
    session.save(file);
    set_status("session saved to " + file.string(), false);
  } catch (const std::exception& e) {
    set_status(e.what(), true);
  }
}

std::optional<select::SurfacePoint> App::pick_at(float x, float y) {
  auto p = scene->pick(x, y);
  if (p) ui.hover_face = p->face;
  return p;
}

GLuint App::thumbnail(const std::string& key, std::shared_ptr<const Mesh> mesh, const std::vector<int>* region) {
  if (!mesh) return 0;
  std::vector<int> vertices = region ? *region : std::vector<int>{};
  const char up = kUpAxes[settings.up_axis];
  const bool labels = settings.labels;
  return thumbs->get(
      key,
      [mesh, vertices = std::move(vertices), up, labels] {
        scene::RenderMeshOptions o;
        o.label_colors = labels;
        o.up = up;
        render::MeshData data = scene::render_mesh_data(*mesh, o);
        if (!vertices.empty()) {
          data.overlay.assign(static_cast<std::size_t>(mesh->num_vertices()), render::Rgba8{0, 0, 0, 0});
          for (int v : vertices) data.overlay[static_cast<std::size_t>(v)] = render::kRetrievedOverlay;
        }
        return data;
      },
      region ? *region : std::vector<int>{});
}

std::string App::result_row(std::size_t i, const QueryOutcome::Hit& h) {
  char text[256];
  if (!h.nodes.empty()) {
    // A structural hit says its matching's cost, the key it is ranked by (kept short: the
    // thumbnail takes the row's right end).
    std::snprintf(text, sizeof text, "%2zu  %s\n    %zu v, %.1f%%, d %.2f", i + 1, h.name.c_str(), h.vertices.size(),
                  100.0 * h.share, h.cost);
    return text;
  }
  std::snprintf(text, sizeof text, "%2zu  %s\n    %zu v, %.1f%% of its mesh", i + 1, h.name.c_str(), h.vertices.size(),
                100.0 * h.share);
  return text;
}

std::string App::answers_over(const QueryOutcome& r) {
  if (r.meshes >= r.total) return {};
  return "answers over " + count_text(r.meshes) + " of " + count_text(r.total) + " meshes, indexing...";
}

std::string App::history_row(std::size_t i) const {
  const auto& e = session.history().entries()[i];
  return std::to_string(i + 1) + ". " + e.action + " (" + std::to_string(e.selection.size()) + " v)";
}

// The status line, the browser's rows (and which one is picked), the history's rows (and which
// one is current).
nlohmann::json App::panel_text() const {
  nlohmann::json j{{"status", status.text}, {"status_is_error", status.error}};
  j["results"] = nlohmann::json::array();
  j["results_error"] = nullptr;
  if (const auto& r = session.results()) {
    for (std::size_t i = 0; i < r->hits.size(); ++i) j["results"].push_back(result_row(i, r->hits[i]));
    if (!r->error.empty()) j["results_error"] = r->error;
  }
  j["picked"] = session.picked();
  j["answers_over"] = session.results() ? answers_over(*session.results()) : std::string();
  const auto& db = session.database();
  j["index"] = {{"meshes", db.database() ? db.database()->entries().size() : 0},
                {"stage", db.stage()},
                {"complete", db.complete()}};
  j["database_skipped"] = scan.skipped;
  j["history"] = nlohmann::json::array();
  for (std::size_t i = 0; i < session.history().entries().size(); ++i) j["history"].push_back(history_row(i));
  j["history_position"] = session.history().position();
  return j;
}

// ------------------------------------------------------------ frames

// What the workers finished since the last frame, onto the status bar.
void App::collect_jobs() {
  if (session.database().poll()) {
    if (session.database().complete())
      set_status(
          "database indexed: " + std::to_string(session.database().database()->num_labeled()) + " labeled meshes",
          false);
    scene->refresh_heat();
    // The answers fill in as meshes get ready: asked again over the new snapshot (in the window;
    // scripts ask with `query`).
    if (options.replay.empty() && session.results() && !session.selection().empty()) requery_ = true;
  }
  if (requery_ && !session.query_running()) {
    requery_ = false;
    query_now();
  }
  if (!session.database().error().empty() && !ui.index_error_shown) {
    ui.index_error_shown = true;
    set_status(session.database().error(), true);
  }
  handle_drops();
  if (session.poll_swap()) report_swap();
  if (session.poll_labeling()) report_labeling();
  if (session.poll_label_from()) report_label_from();
  if (session.poll_query()) {
    ++ui.results_generation;
    thumbs->drop("r:");
    const auto& r = *session.results();
    if (r.error.empty()) {
      std::string text = std::to_string(r.hits.size()) + " regions retrieved" + (r.structural ? " by structure" : "") +
                         " (" + std::to_string(int(r.ms)) + " ms)";
      if (const std::string over = answers_over(r); !over.empty()) text += "; " + over;
      if (r.meshes_without > 0)
        text += "; " + std::to_string(r.meshes_without) +
                (r.structural ? " meshes have no node matching the painted ones"
                              : " meshes have none of the painted labels");
      set_status(text, false);
    } else {
      set_status("query: " + r.error, true);
    }
  }
  // With --save-session the session is saved after every change of the history (atomic).
  if (!options.session_out.empty() && session.has_mesh() && autosaved_ != session.history().key()) {
    autosaved_ = session.history().key();
    save_session(options.session_out);
  }
}

void App::new_frame() {
  ImGui_ImplOpenGL3_NewFrame();
  if (surface.window) {
    ImGui_ImplGlfw_NewFrame();
    // ImGui 1.86's GLFW backend reads the cursor only while the window has the focus; hover
    // and painting should follow the cursor anyway (also without a window manager).
    if (!glfwGetWindowAttrib(surface.window, GLFW_FOCUSED)) {
      double cx = 0, cy = 0;
      glfwGetCursorPos(surface.window, &cx, &cy);
      int ww = 0, wh = 0;
      glfwGetWindowSize(surface.window, &ww, &wh);
      if (cx >= 0 && cy >= 0 && cx < ww && cy < wh) ImGui::GetIO().MousePos = ImVec2(float(cx), float(cy));
    }
  } else {
    ImGuiIO& io = ImGui::GetIO();
    io.DisplaySize = ImVec2(float(surface.width), float(surface.height));
    io.DisplayFramebufferScale = ImVec2(1.0f, 1.0f);
    io.DeltaTime = 1.0f / 60.0f;
    io.MousePos = ImVec2(-FLT_MAX, -FLT_MAX);
  }
  ImGui::NewFrame();
}

// The left panel (database, view, brush, labels), the right one (results, swap, history), the
// status bar and the help window.
void App::draw_panels() {
  ImGuiIO& io = ImGui::GetIO();
  ImGui::SetNextWindowPos(ImVec2(0, 0));
  ImGui::SetNextWindowSize(ImVec2(kPanelWidth, io.DisplaySize.y - kStatusHeight));
  ImGui::Begin("Graft", nullptr, kDockedFlags);
  database_panel(*this);
  ImGui::Separator();
  view_panel(*this);
  ImGui::Separator();
  brush_panel(*this);
  ImGui::Separator();
  labels_panel(*this);
  ImGui::End();

  ImGui::SetNextWindowPos(ImVec2(io.DisplaySize.x - kRightWidth, 0));
  ImGui::SetNextWindowSize(ImVec2(kRightWidth, io.DisplaySize.y - kStatusHeight));
  ImGui::Begin("Results", nullptr, kDockedFlags);
  results_panel(*this);
  structure_panel(*this);
  ellipsoid_panel(*this);
  ImGui::Separator();
  swap_panel(*this);
  ImGui::Separator();
  history_panel(*this);
  ImGui::End();

  help_window(*this);
  status_bar(*this);
  structure_overlay(*this);
}

void App::draw_frame() {
  collect_jobs();
  scene->sync();
  new_frame();
  if (surface.window) {
    handle_keys(*this);
    handle_mouse(*this);
  }
  draw_panels();
  ImGui::Render();
  scene->sync();
  // Thumbnails asked for by this frame's lists: a few per frame in the window (the UI stays
  // smooth while a long list fills in), all at once in scripts (screenshots are repeatable).
  if (thumb_up_ != settings.up_axis || thumb_labels_ != settings.labels) {
    thumbs->drop();
    thumb_up_ = settings.up_axis;
    thumb_labels_ = settings.labels;
  }
  thumbs->render_pending(*renderer, scene->camera(), options.replay.empty() ? 2 : -1);

  int fw = 0, fh = 0, ww = 0, wh = 0;
  surface.framebuffer_size(fw, fh);
  surface.window_size(ww, wh);
  const float sx = static_cast<float>(fw) / static_cast<float>(std::max(ww, 1));
  const float sy = static_cast<float>(fh) / static_cast<float>(std::max(wh, 1));
  if (surface.target) {
    surface.target->bind();
  } else {
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
  }
  glViewport(0, 0, fw, fh);
  glDisable(GL_SCISSOR_TEST);
  // The panels' background is this clear (kPanelFlags): a fill costs far less than ImGui's
  // blended quads over a third of the window on a software rasterizer.
  const ImVec4 panel = ImGui::GetStyle().Colors[ImGuiCol_WindowBg];
  glClearColor(panel.x, panel.y, panel.z, 1.0f);
  glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
  const GLuint fbo = surface.target ? surface.target->framebuffer() : 0;
  const render::Viewport vp = scene->draw(fbo, fw, fh, sx, sy);
  draw_ui(scene->view_rect(), vp, fw, fh, fbo);
}

// ImGui's picture, or, when its draw lists are byte for byte those of the last frame and all of
// them are clipped to outside the 3D view (`view` in ImGui's coordinates; `vp` in the
// framebuffer's), the pixels around the view copied from the frame before: ImGui touches no
// pixel outside its clip rectangles, so they are the same picture.
void App::draw_ui(const Rect& view, const render::Viewport& vp, int fw, int fh, GLuint fbo) {
  ImDrawData* data = ImGui::GetDrawData();
  ui_bytes_.clear();
  bool outside = true;
  auto append = [&](const void* p, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    ui_bytes_.insert(ui_bytes_.end(), b, b + n);
  };
  append(&data->DisplaySize, sizeof(data->DisplaySize));
  append(&data->FramebufferScale, sizeof(data->FramebufferScale));
  for (int i = 0; i < data->CmdListsCount; ++i) {
    const ImDrawList* list = data->CmdLists[i];
    append(list->VtxBuffer.Data, sizeof(ImDrawVert) * static_cast<std::size_t>(list->VtxBuffer.Size));
    append(list->IdxBuffer.Data, sizeof(ImDrawIdx) * static_cast<std::size_t>(list->IdxBuffer.Size));
    for (const ImDrawCmd& cmd : list->CmdBuffer) {
      append(&cmd.ClipRect, sizeof(cmd.ClipRect));
      append(&cmd.TextureId, sizeof(cmd.TextureId));
      append(&cmd.VtxOffset, sizeof(cmd.VtxOffset));
      append(&cmd.IdxOffset, sizeof(cmd.IdxOffset));
      append(&cmd.ElemCount, sizeof(cmd.ElemCount));
      if (cmd.UserCallback) outside = false;
      const ImVec4& c = cmd.ClipRect;
      if (c.z > view.x && c.x < view.x + view.w && c.w > view.y && c.y < view.y + view.h) outside = false;
    }
  }
  const bool same = outside && ui_bytes_ == last_ui_bytes_;
  std::swap(ui_bytes_, last_ui_bytes_);
  const std::vector<render::Viewport> around = render::rects_around(vp, fw, fh);
  if (same && ui_cache_.restore(fbo, fw, fh, around)) return;
  ui_cache_.drop();
  ImGui_ImplOpenGL3_RenderDrawData(data);
  if (same) ui_cache_.store(fbo, fw, fh, around);
}

render::Image App::read_frame() {
  int fw = 0, fh = 0;
  surface.framebuffer_size(fw, fh);
  if (surface.target) return surface.target->read_image();
  render::Image image;
  image.width = fw;
  image.height = fh;
  image.rgba.resize(static_cast<std::size_t>(fw) * fh * 4);
  glBindFramebuffer(GL_FRAMEBUFFER, 0);
  glReadBuffer(GL_BACK);
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadPixels(0, 0, fw, fh, GL_RGBA, GL_UNSIGNED_BYTE, image.rgba.data());
  render::flip_rows(image);
  for (std::size_t i = 3; i < image.rgba.size(); i += 4) image.rgba[i] = 255;
  return image;
}

}  // namespace graft::gui
