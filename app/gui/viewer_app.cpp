#include "app/gui/viewer_app.hpp"

// glad first: it must see no other OpenGL header before it.
#include "render/gl.hpp"
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <imgui.h>
#include <nlohmann/json.hpp>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>

#if defined(__SANITIZE_ADDRESS__)
#include <dlfcn.h>
#include <link.h>
#endif

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <stdexcept>
#include <vector>

#include <cfloat>
#include <cstdint>
#include <fstream>
#include <iostream>
#include <sstream>

#include "app/gui/database_scan.hpp"
#include "app/gui/replay_script.hpp"
#include "app/gui/session.hpp"
#include "app/gui/settings.hpp"
#include "app/gui/thumbnails.hpp"
#include "core/util/atomic_file.hpp"
#include "core/util/error.hpp"
#include "core/util/text.hpp"
#include "render/offscreen_context.hpp"
#include "render/render_target.hpp"
#include "app/scene/render_mesh.hpp"
#include "core/mesh/io.hpp"
#include "render/image.hpp"
#include "render/renderer.hpp"
#include "render/picture_cache.hpp"

namespace graft::gui {
namespace {

std::string g_glfw_error;  // the last message GLFW reported
void on_glfw_error(int code, const char* message) {
  g_glfw_error = std::string(message ? message : "unknown") + " (GLFW error " + std::to_string(code) + ")";
}

#if defined(__SANITIZE_ADDRESS__)
// Sanitized builds: Mesa's DRI driver (swrast_dri.so) leaks a little and is unloaded by
// glfwTerminate, after which LeakSanitizer cannot name it and so cannot apply the suppression
// below. Pinning the already loaded driver keeps its name in the report.
void pin_gl_driver() {
  dl_iterate_phdr(
      [](dl_phdr_info* info, std::size_t, void*) {
        const std::string name = info->dlpi_name ? info->dlpi_name : "";
        if (name.find("_dri.so") != std::string::npos) dlopen(name.c_str(), RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE);
        return 0;
      },
      nullptr);
}
#else
void pin_gl_driver() {}
#endif

}  // namespace
}  // namespace graft::gui

// Read by LeakSanitizer's runtime in sanitized builds; an unused function otherwise.
extern "C" const char* __lsan_default_suppressions() {
  return "leak:libOSMesa.so\nleak:swrast_dri.so\nleak:libGLX_mesa.so\nleak:libX11.so\n";
}

namespace graft::gui {
namespace {

constexpr float kPanelWidth = 320.0f;
constexpr float kRightWidth = 300.0f;
constexpr float kStatusHeight = 26.0f;
// The docked panels (left, right, status bar) draw no background of their own: the frame is
// cleared to their color first (draw_frame).
constexpr ImGuiWindowFlags kPanelFlags = ImGuiWindowFlags_NoBackground;
constexpr double kMinAnswerScale = 0.25, kMaxAnswerScale = 4.0;  // the precise - loose slider
constexpr float kThumbRow = 40.0f;  // height of a mesh list or results row, its thumbnail square
constexpr render::Rgba8 kBrushPreview{255, 210, 40, 150};

ImVec4 imgui_color(const render::Rgb8& c) { return ImVec4(c[0] / 255.0f, c[1] / 255.0f, c[2] / 255.0f, 1.0f); }

// Where frames go: a GLFW window, or an OSMesa framebuffer of a fixed size (headless).
struct RenderSurface {
  GLFWwindow* window = nullptr;
  render::RenderTarget* target = nullptr;  // headless
  int width = 1280, height = 800;          // headless size

  // In screen coordinates and in pixels (they differ on high-DPI screens; headless, both are the size).
  void window_size(int& w, int& h) const { size_from(glfwGetWindowSize, w, h); }
  void framebuffer_size(int& w, int& h) const { size_from(glfwGetFramebufferSize, w, h); }

 private:
  void size_from(void (*get)(GLFWwindow*, int*, int*), int& w, int& h) const {
    if (window) {
      get(window, &w, &h);
    } else {
      w = width;
      h = height;
    }
  }
};

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return {};
  return s.substr(b, s.find_last_not_of(" \t\r") - b + 1);
}

// Key presses as GLFW reports them, consumed once per frame. ImGui 1.86 (Debian 12) only keeps
// the key state, so a press and release within one frame (a quick tap, or xdotool's `key`) would
// never be seen by IsKeyPressed; the queue keeps every press.
struct KeyPress {
  int key = 0;
  int mods = 0;
  bool repeat = false;
};
std::vector<KeyPress> g_key_presses;
// Files and folders dropped on the window, consumed by the next frame.
std::vector<std::string> g_dropped;
void on_drop(GLFWwindow*, int count, const char** paths) {
  for (int i = 0; i < count; ++i) g_dropped.emplace_back(paths[i]);
}
void on_key(GLFWwindow*, int key, int, int action, int mods) {
  if (action == GLFW_PRESS || action == GLFW_REPEAT) g_key_presses.push_back({key, mods, action == GLFW_REPEAT});
}

class ViewerApp {
 public:
  ViewerApp(RenderSurface surface, const GuiOptions& options, const Settings& settings = {})
      : surface_(surface), options_(options), settings_(settings) {
    renderer_ = std::make_unique<render::Renderer>();
    thumbs_ = std::make_unique<Thumbnails>(96);
    session_.brush_fraction = settings.brush_fraction;
    up_axis_ = settings.up_axis;
    draw_.shading = settings.flat ? render::Shading::flat : render::Shading::smooth;
    draw_.wireframe = settings.wireframe;
    label_colors_ = settings.labels;
    swap_params_.elasticity = settings.elasticity;
    swap_params_.iterations = settings.iterations;
    swap_params_.overlap = settings.overlap;
    session_.answer.scale = settings.answer_scale;
    database_text_ = options.database.string();
    rescan();
    if (!options.mesh.empty()) open(options.mesh);
  }

  ~ViewerApp() {
    thumbs_.reset();
    view_cache_.reset();
    ui_cache_.reset();
    background_cache_.reset();
    source_.reset();  // GL objects go while the context is still current
    target_.reset();
    renderer_.reset();
  }

  int run() {
    if (!options_.replay.empty()) return run_replay();
    int frame = 0;
    while (!glfwWindowShouldClose(surface_.window)) {
      if (options_.quit_after_frames > 0 || session_.database().running() || session_.query_running() ||
          session_.swap_running()) {
        glfwPollEvents();
      } else {
        glfwWaitEventsTimeout(1.0 / 30.0);  // idle without spinning; input wakes it at once
      }
      draw_frame();
      ++frame;
      const bool last = options_.quit_after_frames > 0 && frame >= options_.quit_after_frames;
      if (last && !options_.screenshot.empty()) save_screenshot(options_.screenshot);
      glfwSwapBuffers(surface_.window);
      if (last) break;
    }
    if (!options_.session_out.empty()) save_session(options_.session_out);
    if (options_.remember) remember_settings();
    return 0;
  }

  // What the next run starts with (the window's place and size, the database, the view, the brush).
  void remember_settings() {
    Settings s = settings_;
    if (scan_.error.empty()) s.database = fs::absolute(database_text_).lexically_normal().string();
    if (surface_.window && !glfwGetWindowAttrib(surface_.window, GLFW_ICONIFIED)) {
      glfwGetWindowPos(surface_.window, &s.window_x, &s.window_y);
      glfwGetWindowSize(surface_.window, &s.window_width, &s.window_height);
    }
    if (session_.has_mesh() && session_.diagonal() > 0.0) s.brush_fraction = session_.brush_radius / session_.diagonal();
    s.up_axis = up_axis_;
    s.flat = draw_.shading == render::Shading::flat;
    s.wireframe = draw_.wireframe;
    s.labels = label_colors_;
    s.elasticity = swap_params_.elasticity;
    s.iterations = swap_params_.iterations;
    s.overlap = swap_params_.overlap;
    s.answer_scale = session_.answer.scale;
    try {
      save_settings(settings_path(), s);
    } catch (const std::exception& e) {
      std::cerr << "graft: warning: settings not saved: " << e.what() << std::endl;
    }
  }

  // One frame, timed (benchmarks); `orbit_radians` turns the camera first (yaw), as a drag would.
  void frame(float orbit_radians = 0.0f) {
    if (orbit_radians != 0.0f) camera_.orbit(orbit_radians, 0.0f);
    draw_frame();
  }

 private:
  // ------------------------------------------------------------ scripted runs
  // A failing action fails the run, not the script: the next lines still run (a screenshot
  // after a failed query still shows the state). Each failure is a `replay:` line; the run
  // then ends with the one `error:` line of the CLI contract, naming the first failure.
  int run_replay() {
    const std::vector<ScriptLine> lines = read_replay_script(options_.replay);
    int failures = 0;
    std::string first;
    draw_frames(2);
    for (std::size_t i = 0; i < lines.size() && !quit_; ++i) {
      const std::string where = options_.replay.string() + ":" + std::to_string(lines[i].number) + ": ";
      try {
        check_replay_line(lines[i].text);
        run_action(lines[i].text);
      } catch (const std::exception& e) {
        const std::string what = escape_text(e.what());
        if (failures++ == 0) first = where + what;
        set_status(what, true);
        std::cerr << "replay: " << where << what << "\n";
      }
      if (surface_.window && glfwWindowShouldClose(surface_.window)) break;
    }
    if (failures > 0) {
      throw InputError(first + (failures > 1 ? " (and " + std::to_string(failures - 1) + " more failed actions)" : ""));
    }
    return 0;
  }

  void draw_frames(int n) {
    for (int k = 0; k < n; ++k) {
      if (surface_.window) glfwPollEvents();
      draw_frame();
      if (surface_.window) glfwSwapBuffers(surface_.window);
    }
  }

  fs::path resolve(const std::string& name) const {
    const fs::path p(name);
    if (p.is_absolute() || fs::exists(p)) return p;
    if (fs::exists(options_.replay.parent_path() / p)) return options_.replay.parent_path() / p;
    if (fs::exists(fs::path(database_text_) / p)) return fs::path(database_text_) / p;
    return p;
  }

  // Lines arrive checked by check_replay_line (replay_script.cpp): a new action needs its entry there.
  void run_action(const std::string& line) {
    std::istringstream s(line);
    std::string verb;
    s >> verb;
    auto need = [&](auto& value, const char* what) {
      if (!(s >> value)) throw InputError("`" + verb + "` needs " + what);
    };
    if (verb == "open") {
      std::string rest;
      std::getline(s, rest);
      open(resolve(trim(rest)));
      if (!session_.has_mesh()) throw InputError(status_);
    } else if (verb == "drop") {  // as if the file or folder were dropped on the window
      std::string rest;
      std::getline(s, rest);
      g_dropped.push_back(resolve(trim(rest)).string());
      handle_drops();
      if (status_is_error_) throw InputError(status_);
    } else if (verb == "view") {
      std::string v;
      need(v, "front|side|top|iso");
      reset_camera(render::parse_view(v));
    } else if (verb == "paint" || verb == "erase") {
      float x = 0, y = 0;
      need(x, "X Y");
      need(y, "X Y");
      double radius = 0;
      if (s >> radius && radius > 0) session_.brush_radius = radius;
      draw_frames(1);
      const auto hit = pick_at(x, y);
      if (!hit) throw InputError("paint: nothing under pixel " + std::to_string(int(x)) + "," + std::to_string(int(y)));
      session_.paint(*hit, session_.brush_radius, verb == "erase");
      after_stroke();
    } else if (verb == "stroke") {  // stroke X0 Y0 X1 Y1 [RADIUS]: a drag in dabs
      float x0, y0, x1, y1;
      need(x0, "X0 Y0 X1 Y1");
      need(y0, "X0 Y0 X1 Y1");
      need(x1, "X0 Y0 X1 Y1");
      need(y1, "X0 Y0 X1 Y1");
      double radius = 0;
      if (s >> radius && radius > 0) session_.brush_radius = radius;
      draw_frames(1);
      session_.begin_stroke(false);
      const int steps = 12;
      for (int k = 0; k <= steps; ++k) {
        const float t = float(k) / steps;
        if (const auto hit = pick_at(x0 + t * (x1 - x0), y0 + t * (y1 - y0))) session_.dab(*hit, session_.brush_radius);
      }
      session_.end_stroke();
      after_stroke();
    } else if (verb == "paint_vertex") {
      int v = 0;
      need(v, "V");
      double radius = 0;
      if (s >> radius && radius > 0) session_.brush_radius = radius;
      if (!session_.has_mesh() || v < 0 || v >= session_.mesh().num_vertices()) throw InputError("no vertex " + std::to_string(v));
      const Mesh& m = session_.mesh();
      const auto vh = m.tri().vertex_handle(static_cast<unsigned>(v));
      for (auto fh : m.tri().vf_range(vh)) {
        select::SurfacePoint p;
        p.face = fh.idx();
        int corner = 0;
        for (auto fv : m.tri().fv_range(fh)) {
          if (fv == vh) break;
          ++corner;
        }
        p.bary = Vec3::Zero();
        p.bary[corner] = 1.0;
        session_.paint(p, session_.brush_radius, false);
        break;
      }
      after_stroke();
    } else if (verb == "answer_scale") {
      double scale = 1.0;
      need(scale, "S");
      if (!(scale >= kMinAnswerScale && scale <= kMaxAnswerScale)) {
        throw InputError("answer_scale must be within [" + std::to_string(kMinAnswerScale) + ", " +
                         std::to_string(kMaxAnswerScale) + "]");
      }
      session_.answer.scale = scale;
    } else if (verb == "clear") {
      session_.clear_selection();
    } else if (verb == "wait_index") {
      session_.database().wait();
    } else if (verb == "query") {
      session_.database().wait();
      session_.start_query();
      session_.wait_query();
      if (session_.results() && !session_.results()->error.empty()) throw InputError(session_.results()->error);
    } else if (verb == "pick_result") {
      int n = 0;
      need(n, "N");
      session_.pick_result(n);
    } else if (verb == "swap") {
      s >> swap_params_.elasticity >> swap_params_.iterations >> swap_params_.overlap;
      compute_swap();
      if (!session_.swap_preview()) throw InputError(status_);
    } else if (verb == "label") {  // label [MODEL]: learned labels (empty: learn from the database)
      std::string rest;
      std::getline(s, rest);
      rest = trim(rest);
      session_.database().wait();
      session_.start_labeling(rest.empty() ? fs::path() : resolve(rest));
      session_.wait_labeling();
      if (!session_.labeling_error().empty()) throw InputError(session_.labeling_error());
      report_labeling();
    } else if (verb == "relabel") {  // relabel NAME: the painted faces get label NAME
      std::string name;
      need(name, "NAME");
      session_.relabel_selection(name);
      set_status("relabeled the painted faces as " + name, false);
    } else if (verb == "accept") {
      session_.accept_swap();
    } else if (verb == "cancel") {
      session_.cancel_swap();
    } else if (verb == "undo") {
      if (!undo()) throw InputError("nothing to undo");
    } else if (verb == "redo") {
      if (!redo()) throw InputError("nothing to redo");
    } else if (verb == "help") {
      show_help_ = !show_help_;
    } else if (verb == "heatmap") {
      int d = -1;
      need(d, "DIMENSION (-1: off)");
      heat_dim_ = d;
    } else if (verb == "frames") {
      int n = 1;
      need(n, "N");
      draw_frames(std::max(0, n));
    } else if (verb == "screenshot") {
      std::string name;
      need(name, "NAME");
      const fs::path dir = options_.screenshot_dir.empty() ? fs::path(".") : options_.screenshot_dir;
      const fs::path file = screenshot_path(dir, name);  // refuses names that leave the folder
      draw_frames(2);
      std::error_code ec;
      fs::create_directories(file.parent_path(), ec);
      save_screenshot(file);
    } else if (verb == "save_session") {
      std::string file;
      need(file, "FILE");
      int times = 1;
      s >> times;
      for (int k = 0; k < std::max(1, times); ++k) session_.save(file);
    } else if (verb == "load_session") {
      std::string file;
      need(file, "FILE");
      session_.restore(resolve(file));
      reset_camera(render::View::iso);
    } else if (verb == "export") {
      std::string file;
      need(file, "FILE");
      session_.export_mesh(file);
    } else if (verb == "panels") {  // panels FILE: the panels' text as JSON (panel_text)
      std::string file;
      need(file, "FILE");
      draw_frames(1);
      write_text_atomically(file, panel_text().dump(2) + "\n");
    } else if (verb == "quit") {
      quit_ = true;
    } else {
      throw InputError("unknown action `" + verb + "`");
    }
    draw_frames(1);
  }

  // The rows of the results browser and of the history as the panels show them (the replay's
  // `panels` writes them, since the golden images cannot tell a changed line of text).
  static std::string result_row(std::size_t i, const QueryOutcome::Hit& h) {
    char text[256];
    std::snprintf(text, sizeof text, "%2zu  %s\n    %zu v, %.1f%% of its mesh", i + 1, h.name.c_str(), h.vertices.size(),
                  100.0 * h.share);
    return text;
  }
  std::string history_row(std::size_t i) const {
    const auto& e = session_.history().entries()[i];
    return std::to_string(i + 1) + ". " + e.action + " (" + std::to_string(e.selection.size()) + " v)";
  }
  // What the panels say: the status line, the browser's rows (and which one is picked), the
  // history's rows (and which one is current).
  nlohmann::json panel_text() const {
    nlohmann::json j{{"status", status_}, {"status_is_error", status_is_error_}};
    j["results"] = nlohmann::json::array();
    j["results_error"] = nullptr;
    if (const auto& r = session_.results()) {
      for (std::size_t i = 0; i < r->hits.size(); ++i) j["results"].push_back(result_row(i, r->hits[i]));
      if (!r->error.empty()) j["results_error"] = r->error;
    }
    j["picked"] = session_.picked();
    j["history"] = nlohmann::json::array();
    for (std::size_t i = 0; i < session_.history().entries().size(); ++i) j["history"].push_back(history_row(i));
    j["history_position"] = session_.history().position();
    return j;
  }

  // ------------------------------------------------------------ state
  // The status bar, echoed to stderr (a terminal that started graft keeps the log; scripts wait on it).
  void set_status(const std::string& raw, bool error) {
    std::string text = escape_text(raw);  // shown in the window and echoed: valid UTF-8, one line
    // In a replay the failing action reports its error itself (run_replay), as one line.
    if (text != status_) std::cerr << (error && options_.replay.empty() ? "graft: error: " : "graft: ") << text << std::endl;
    status_ = std::move(text);
    status_is_error_ = error;
  }

  // The fitted ellipsoid, one row per label it constrains: the bar spans the label's normalized
  // distances on the source (0 at the left), the band is center +- axis (what q < 1 accepts along
  // that label alone), the tick is the center. Unconstrained labels are listed as such.
  void draw_ellipsoid() {
    const auto& results = session_.results();
    if (!results || !results->error.empty() || !session_.database().ready()) return;
    if (!ImGui::CollapsingHeader("Ellipsoid axes")) return;
    const select::Ellipsoid& e = results->ellipsoid;
    const auto& space = session_.database().database()->label_space();
    double top = 0.0;
    for (int d = 0; d < e.dims() && d < static_cast<int>(space.size()); ++d) {
      if (std::isfinite(e.axes[d])) top = std::max(top, e.center[d] + e.axes[d]);
    }
    if (top <= 0.0) top = 1.0;
    ImDrawList* draw = ImGui::GetWindowDrawList();
    const float name_w = 80.0f, bar_h = 10.0f;
    for (int d = 0; d < e.dims() && d < static_cast<int>(space.size()); ++d) {
      ImGui::TextUnformatted(space[static_cast<std::size_t>(d)].c_str());
      ImGui::SameLine(name_w);
      if (!std::isfinite(e.axes[d])) {
        ImGui::TextDisabled("unconstrained");
        continue;
      }
      const ImVec2 p = ImGui::GetCursorScreenPos();
      const float w = std::max(40.0f, ImGui::GetContentRegionAvail().x - 4.0f);
      auto x_of = [&](double v) { return p.x + static_cast<float>(std::clamp(v / top, 0.0, 1.0)) * w; };
      draw->AddRectFilled(ImVec2(p.x, p.y + 3), ImVec2(p.x + w, p.y + 3 + bar_h), IM_COL32(215, 215, 220, 255));
      draw->AddRectFilled(ImVec2(x_of(e.center[d] - e.axes[d]), p.y + 3),
                          ImVec2(std::max(x_of(e.center[d] + e.axes[d]), x_of(e.center[d] - e.axes[d]) + 1.0f), p.y + 3 + bar_h),
                          IM_COL32(240, 0, 210, 200));
      draw->AddLine(ImVec2(x_of(e.center[d]), p.y + 1), ImVec2(x_of(e.center[d]), p.y + 5 + bar_h), IM_COL32(30, 30, 30, 255), 2.0f);
      ImGui::Dummy(ImVec2(w, bar_h + 6));
      if (ImGui::IsItemHovered()) {
        ImGui::SetTooltip("%s: center %.3f, axis %.3f", space[static_cast<std::size_t>(d)].c_str(), e.center[d], e.axes[d]);
      }
    }
    ImGui::TextDisabled("%d COBYLA evaluations", e.evaluations);
  }

  // The thumbnail texture of a mesh (with `region` in the retrieved color), 0 until rendered.
  GLuint thumbnail(const std::string& key, std::shared_ptr<const Mesh> mesh, const std::vector<int>* region) {
    if (!mesh) return 0;
    std::vector<int> vertices = region ? *region : std::vector<int>{};
    const char up = kUpAxes[up_axis_];
    const bool labels = label_colors_;
    return thumbs_->get(key, [mesh, vertices = std::move(vertices), up, labels] {
      scene::RenderMeshOptions o;
      o.label_colors = labels;
      o.up = up;
      render::MeshData data = scene::render_mesh_data(*mesh, o);
      if (!vertices.empty()) {
        data.overlay.assign(static_cast<std::size_t>(mesh->num_vertices()), render::Rgba8{0, 0, 0, 0});
        for (int v : vertices) data.overlay[static_cast<std::size_t>(v)] = render::kRetrievedOverlay;
      }
      return data;
    }, region ? *region : std::vector<int>{});
  }
  static void thumb_image(GLuint tex, float size) {
    // The texture's first row is the bottom one (OpenGL): flipped by the texture coordinates.
    ImGui::Image(reinterpret_cast<ImTextureID>(static_cast<std::intptr_t>(tex)), ImVec2(size, size), ImVec2(0, 1),
                 ImVec2(1, 0));
  }

  // A dropped folder becomes the database; a dropped mesh file is opened.
  void handle_drops() {
    std::vector<std::string> dropped;
    dropped.swap(g_dropped);
    for (const std::string& path : dropped) {
      std::error_code ec;
      if (fs::is_directory(path, ec)) {
        database_text_ = path;
        rescan();
      } else if (fs::is_regular_file(path, ec)) {
        open(path);
      } else {
        set_status("dropped " + path + ": neither a folder nor a file", true);
      }
    }
  }

  // A small folder browser: the sub-folders of picker_dir_, up, and "Use this folder".
  void draw_folder_picker() {
    ImGui::SetNextWindowSize(ImVec2(460, 380), ImGuiCond_Appearing);
    if (!ImGui::BeginPopupModal("Choose a database folder", nullptr, ImGuiWindowFlags_NoSavedSettings)) return;
    ImGui::TextWrapped("%s", picker_dir_.string().c_str());
    if (ImGui::Button("Up") && picker_dir_.has_parent_path()) picker_dir_ = picker_dir_.parent_path();
    ImGui::SameLine();
    if (ImGui::Button("Use this folder")) {
      database_text_ = picker_dir_.string();
      rescan();
      ImGui::CloseCurrentPopup();
    }
    ImGui::SameLine();
    if (ImGui::Button("Cancel")) ImGui::CloseCurrentPopup();
    ImGui::BeginChild("folders", ImVec2(0, 0), true);
    std::vector<fs::path> folders;
    std::error_code ec;
    for (fs::directory_iterator it(picker_dir_, fs::directory_options::skip_permission_denied, ec), end;
         !ec && it != end; it.increment(ec)) {
      std::error_code e2;
      if (it->is_directory(e2) && it->path().filename().string().rfind('.', 0) != 0) folders.push_back(it->path());
    }
    std::sort(folders.begin(), folders.end());
    fs::path next;
    for (const fs::path& f : folders) {
      if (ImGui::Selectable((f.filename().string() + "/").c_str(), false, ImGuiSelectableFlags_AllowDoubleClick)) {
        next = f;
      }
    }
    if (folders.empty()) ImGui::TextDisabled(ec ? "cannot list this folder" : "no sub-folders");
    ImGui::EndChild();
    if (!next.empty()) picker_dir_ = next;
    ImGui::EndPopup();
  }

  void rescan() {
    scan_ = scan_database(database_text_);
    if (!scan_.error.empty()) {
      set_status(scan_.error, true);
      return;
    }
    set_status(std::to_string(scan_.entries.size()) + " meshes in " + database_text_, false);
    if (!scan_.entries.empty()) session_.database().start(database_text_);
  }

  void open(const fs::path& path) {
    try {
      session_.open(path);
      reset_camera(render::View::iso);
      const Mesh& m = session_.mesh();
      std::string text = path.filename().string() + ": " + std::to_string(m.num_vertices()) + " vertices, " +
                         std::to_string(m.num_faces()) + " faces, " +
                         (m.has_labels() ? std::to_string(m.label_names().size()) + " labels" : std::string("unlabeled"));
      if (!m.warnings.empty()) text += "; warning: " + m.warnings.front();
      set_status(text, false);
    } catch (const std::exception& e) {
      set_status("cannot show " + path.string() + ": " + e.what(), true);
    }
  }

  // Fit + query in the background after each stroke (scripts ask with `query` instead, so
  // that their screenshots do not depend on when the worker finishes).
  void after_stroke() {
    if (!options_.replay.empty()) return;
    query_now();
  }
  void query_now() {
    if (session_.selection().empty() || !session_.database().ready()) return;
    try {
      session_.start_query();
    } catch (const std::exception& e) {
      set_status(e.what(), true);
    }
  }

  bool undo() {
    const std::string what = session_.history().empty() ? "" : session_.history().current().action;
    if (!session_.undo()) return false;
    set_status("undid " + what, false);
    return true;
  }
  bool redo() {
    if (!session_.redo()) return false;
    set_status("redid " + session_.history().current().action, false);
    return true;
  }

  // Synchronous (scripts): the preview is there when it returns.
  void compute_swap() {
    try {
      session_.compute_swap(swap_params_);
      report_swap();
    } catch (const std::exception& e) {
      set_status(std::string("swap: ") + e.what(), true);
    }
  }

  // The Swap button: the work goes to a thread, draw_frame() collects it.
  void start_swap() {
    try {
      session_.start_swap(swap_params_);
      set_status("swapping...", false);
    } catch (const std::exception& e) {
      set_status(std::string("swap: ") + e.what(), true);
    }
  }

  void report_swap() {
    if (!session_.swap_error().empty()) {
      set_status("swap: " + session_.swap_error(), true);
    } else if (session_.swap_preview()) {
      set_status("swap preview: " + std::to_string(session_.swap_preview()->mesh.num_vertices()) + " vertices (" +
                     std::to_string(int(session_.swap_ms())) + " ms); accept or cancel",
                 false);
    }
  }

  void save_session(const fs::path& file) {
    try {
      session_.save(file);
      set_status("session saved to " + file.string(), false);
    } catch (const std::exception& e) {
      set_status(e.what(), true);
    }
  }

  // Keeps the drawables in step with the session.
  void sync_drawables() {
    if (!session_.has_mesh()) {
      source_.reset();
      return;
    }
    const auto mesh = session_.mesh_ptr();
    if (!source_ || source_mesh_ != mesh.get() || source_up_ != up_axis_ || source_labels_ != label_colors_) {
      scene::RenderMeshOptions o;
      o.label_colors = label_colors_;
      o.up = kUpAxes[up_axis_];
      source_ = std::make_unique<render::DrawableMesh>(scene::render_mesh_data(*mesh, o));
      const bool fresh = source_mesh_ == nullptr || source_up_ != up_axis_;
      source_mesh_ = mesh.get();
      source_up_ = up_axis_;
      source_labels_ = label_colors_;
      overlay_key_.clear();
      heat_key_ = -2;
      if (fresh) reset_camera(render::View::iso);
    }
    // Selection plus the brush preview under the cursor.
    const auto& sel = session_.live_selection();
    std::string key = std::to_string(sel.size()) + ":" + std::to_string(sel.empty() ? 0 : sel.front() + 7 * sel.back()) +
                      ":" + std::to_string(session_.history().position()) + ":" +
                      std::to_string(brush_preview_.size()) + ":" +
                      std::to_string(brush_preview_.empty() ? -1 : brush_preview_.front());
    if (key != overlay_key_) {
      auto overlay = scene::selection_overlay(mesh->num_vertices(), sel);
      for (int v : brush_preview_) {
        auto& o = overlay[static_cast<std::size_t>(v)];
        if (o[3] == 0) o = kBrushPreview;
      }
      source_->set_overlay(overlay);
      overlay_key_ = key;
    }
    if (heat_dim_ != heat_key_) {
      heat_key_ = heat_dim_;
      std::vector<float> scalar;
      if (heat_dim_ >= 0) {
        try {
          const auto* index = session_.database().index();
          const auto* e = index ? index->database().find(session_.mesh_path()) : nullptr;
          if (e && e->labeled() && heat_dim_ < index->dims()) {
            const auto& d = index->descriptor(static_cast<int>(e - index->database().entries().data()));
            scalar.resize(static_cast<std::size_t>(d.rows()));
            for (int v = 0; v < d.rows(); ++v) {
              const double x = d(v, heat_dim_);
              scalar[static_cast<std::size_t>(v)] = std::isfinite(x) ? float(x) : 0.0f;
            }
          }
        } catch (const std::exception& e) {
          set_status(e.what(), true);
        }
      }
      source_->set_scalar(scalar);
      draw_.color_mode = scalar.empty() ? render::ColorMode::colors : render::ColorMode::scalar;
    }
    // The picked result's target mesh, or the swap preview, beside the source.
    const void* want = nullptr;
    std::string want_key;
    const auto& results = session_.results();
    if (session_.swap_preview()) {
      want = &session_.swap_preview()->mesh;
      want_key = "swap";
    } else if (results && session_.picked() >= 0) {
      want = &results->hits[static_cast<std::size_t>(session_.picked())];
      want_key = "hit" + std::to_string(session_.picked());
    }
    const bool had_target = target_ != nullptr;
    if (!want) {
      target_.reset();
      target_key_.clear();
      if (had_target) {
        // Back to the whole view: the camera from before the split, so undo looks the same.
        if (saved_camera_) camera_ = *saved_camera_;
        else reframe_source();
        saved_camera_.reset();
      }
      return;
    }
    if (target_key_ == want_key && target_ptr_ == want) return;
    target_key_ = want_key;
    target_ptr_ = want;
    scene::RenderMeshOptions o;
    o.label_colors = label_colors_;
    o.up = kUpAxes[up_axis_];
    try {
      if (session_.swap_preview()) {
        target_ = std::make_unique<render::DrawableMesh>(scene::render_mesh_data(session_.swap_preview()->mesh, o));
      } else {
        const auto& hit = results->hits[static_cast<std::size_t>(session_.picked())];
        const auto& entry = session_.database().database()->entries()[static_cast<std::size_t>(hit.entry)];
        target_ = std::make_unique<render::DrawableMesh>(scene::render_mesh_data(*entry.mesh, o));
        std::vector<render::Rgba8> overlay(static_cast<std::size_t>(entry.mesh->num_vertices()), render::Rgba8{0, 0, 0, 0});
        for (int v : hit.vertices) overlay[static_cast<std::size_t>(v)] = render::kRetrievedOverlay;
        target_->set_overlay(overlay);
      }
      target_camera_ = render::OrbitCamera();
      target_camera_.yaw = camera_.yaw;
      target_camera_.pitch = camera_.pitch;
      float x, y, w, h;
      view_rect(x, y, w, h);
      target_camera_.frame_points(target_->positions(), (w * 0.5f) / h, 1.15f);
      if (!had_target) {
        saved_camera_ = camera_;
        reframe_source();
      }
    } catch (const std::exception& e) {
      target_.reset();
      set_status(e.what(), true);
    }
  }

  // Keeps the view direction, frames the source for its (new) part of the view.
  void reframe_source() {
    if (!source_) return;
    float x, y, w, h;
    source_rect(x, y, w, h);
    camera_.frame_points(source_->positions(), w / h, 1.15f);
  }

  void reset_camera(render::View view) {
    camera_ = render::OrbitCamera();
    camera_.set_view(view);
    sync_drawables();
    float x, y, w, h;
    view_rect(x, y, w, h);
    if (source_) camera_.frame_points(source_->positions(), (target_ ? w * 0.5f : w) / h, 1.15f);
    target_key_.clear();
    saved_camera_.reset();
  }

  // The 3D view in window coordinates (y down), between the panels, above the status bar.
  void view_rect(float& x, float& y, float& w, float& h) const {
    int ww = 0, wh = 0;
    surface_.window_size(ww, wh);
    x = kPanelWidth;
    y = 0.0f;
    w = std::max(1.0f, static_cast<float>(ww) - kPanelWidth - kRightWidth);
    h = std::max(1.0f, static_cast<float>(wh) - kStatusHeight);
  }
  // The source's part of it: all, or its left half when a target is shown beside.
  void source_rect(float& x, float& y, float& w, float& h) const {
    view_rect(x, y, w, h);
    if (target_) w *= 0.5f;
  }

  std::optional<select::SurfacePoint> pick_at(float mx, float my) {
    if (!source_) return std::nullopt;
    float vx, vy, vw, vh;
    source_rect(vx, vy, vw, vh);
    if (mx < vx || my < vy || mx >= vx + vw || my >= vy + vh) return std::nullopt;
    int fw = 0, fh = 0, ww = 0, wh = 0;
    surface_.framebuffer_size(fw, fh);
    surface_.window_size(ww, wh);
    const float sx = static_cast<float>(fw) / static_cast<float>(std::max(ww, 1));
    const float sy = static_cast<float>(fh) / static_cast<float>(std::max(wh, 1));
    const render::PickResult pick = renderer_->pick(*source_, camera_, int(vw * sx), int(vh * sy), int((mx - vx) * sx),
                                                    int((my - vy) * sy));
    if (!pick.hit) return std::nullopt;
    select::SurfacePoint p;
    p.face = pick.face;
    p.bary = Vec3(pick.barycentric.x, pick.barycentric.y, pick.barycentric.z);
    hover_face_ = pick.face;
    return p;
  }

  // ------------------------------------------------------------ input
  void handle_keys() {
    ImGuiIO& io = ImGui::GetIO();
    std::vector<KeyPress> presses;
    presses.swap(g_key_presses);
    if (io.WantTextInput) return;
    for (const KeyPress& k : presses) {
      const bool ctrl = (k.mods & GLFW_MOD_CONTROL) != 0, shift = (k.mods & GLFW_MOD_SHIFT) != 0;
      const bool first = !k.repeat;
      if (ctrl && k.key == GLFW_KEY_Z && first) {
        if (shift) redo();
        else undo();
      }
      if (ctrl && k.key == GLFW_KEY_Y && first) redo();
      if (k.key == GLFW_KEY_LEFT_BRACKET) session_.brush_radius /= 1.15;
      if (k.key == GLFW_KEY_RIGHT_BRACKET) session_.brush_radius *= 1.15;
      if (first && (k.key == GLFW_KEY_F1 || (shift && k.key == GLFW_KEY_SLASH))) show_help_ = !show_help_;
      if (!ctrl && first && k.key == GLFW_KEY_E) erase_mode_ = !erase_mode_;
      if (!ctrl && first && k.key == GLFW_KEY_F) reset_camera(render::View::iso);
      if (first && k.key == GLFW_KEY_ESCAPE) session_.cancel_swap();
      if (ctrl && first && k.key == GLFW_KEY_Q && surface_.window) glfwSetWindowShouldClose(surface_.window, 1);
    }
  }

  void handle_mouse() {
    ImGuiIO& io = ImGui::GetIO();
    float vx, vy, vw, vh;
    source_rect(vx, vy, vw, vh);
    const ImVec2 m = io.MousePos;
    const bool inside = m.x >= vx && m.y >= vy && m.x < vx + vw && m.y < vy + vh;
    if (!io.WantCaptureMouse && inside) {
      for (int b = 0; b < 3; ++b) {
        if (ImGui::IsMouseClicked(b)) drag_button_ = b;
      }
      if (io.MouseWheel != 0.0f) {
        if (io.KeyCtrl) {
          session_.brush_radius *= std::pow(1.1, double(io.MouseWheel));
        } else {
          camera_.zoom(std::pow(0.88f, io.MouseWheel));
        }
      }
    }
    hover_face_ = -1;
    std::optional<select::SurfacePoint> under;
    if (source_ && inside && !io.WantCaptureMouse) under = pick_at(m.x, m.y);
    // Left drag on the surface paints (erases with shift or in erase mode); right drag erases;
    // left drag off the surface orbits, middle drag or alt-drag pans.
    if (drag_button_ >= 0 && ImGui::IsMouseClicked(drag_button_)) {
      painting_ = (drag_button_ == 0 || drag_button_ == 1) && under.has_value() && !io.KeyAlt;
      if (painting_) session_.begin_stroke(drag_button_ == 1 || io.KeyShift || erase_mode_);
    }
    if (drag_button_ >= 0 && !ImGui::IsMouseDown(drag_button_)) {
      drag_button_ = -1;
      if (painting_) {
        painting_ = false;
        session_.end_stroke();
        after_stroke();
      }
    }
    if (drag_button_ >= 0) {
      if (painting_) {
        if (under) session_.dab(*under, session_.brush_radius);
      } else {
        const ImVec2 d = io.MouseDelta;
        if (drag_button_ == 2 || io.KeyAlt || drag_button_ == 1) {
          camera_.pan(d.x, d.y, vh);
        } else {
          camera_.orbit(-d.x * 0.008f, d.y * 0.008f);
        }
      }
    }
    brush_preview_.clear();
    if (under && session_.has_mesh()) brush_preview_ = select::brush_disk(session_.mesh(), *under, session_.brush_radius);
  }

  // ------------------------------------------------------------ panels
  void draw_panel() {
    ImGuiIO& io = ImGui::GetIO();
    ImGui::SetNextWindowPos(ImVec2(0, 0));
    ImGui::SetNextWindowSize(ImVec2(kPanelWidth, io.DisplaySize.y - kStatusHeight));
    ImGui::Begin("Graft", nullptr,
                 ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse |
                     ImGuiWindowFlags_NoTitleBar | ImGuiWindowFlags_NoSavedSettings | kPanelFlags);
    ImGui::TextUnformatted("Database");
    char buffer[1024];
    std::snprintf(buffer, sizeof buffer, "%s", database_text_.c_str());
    ImGui::SetNextItemWidth(-70.0f);
    if (ImGui::InputText("##db", buffer, sizeof buffer, ImGuiInputTextFlags_EnterReturnsTrue)) {
      database_text_ = buffer;
      rescan();
    } else {
      database_text_ = buffer;
    }
    ImGui::SameLine();
    if (ImGui::Button("Rescan")) rescan();
    if (ImGui::SmallButton("Browse...")) {
      std::error_code ec;
      picker_dir_ = fs::is_directory(database_text_, ec) ? fs::absolute(database_text_).lexically_normal()
                                                         : fs::current_path(ec);
      ImGui::OpenPopup("Choose a database folder");
    }
    ImGui::SameLine();
    ImGui::TextDisabled("or drop a folder on the window");
    draw_folder_picker();
    const auto& db = session_.database();
    if (db.running()) {
      ImGui::ProgressBar(db.progress(), ImVec2(-1, 0), "indexing...");
    } else if (!db.error().empty()) {
      ImGui::TextColored(ImVec4(0.78f, 0.1f, 0.08f, 1.0f), "index failed");
    } else if (db.ready()) {
      ImGui::TextDisabled("indexed: %d labeled meshes, %zu labels", db.database()->num_labeled(),
                          db.database()->label_space().size());
    }

    const float list_height = std::max(100.0f, ImGui::GetContentRegionAvail().y - 380.0f);
    ImGui::BeginChild("meshes", ImVec2(0, list_height), true);
    for (std::size_t i = 0; i < scan_.entries.size(); ++i) {
      const DatabaseEntry& e = scan_.entries[i];
      const fs::path absolute = fs::absolute(e.path);
      const bool current = session_.has_mesh() && !session_.mesh_path().empty() && absolute == session_.mesh_path();
      // The index knows labels inside the mesh file too (PLY); the quick scan only label files.
      const auto* indexed = db.database() ? db.database()->find(absolute) : nullptr;
      const bool labeled = indexed ? indexed->labeled() : e.labeled;
      std::string label = e.display_name + (labeled ? "" : "  (unlabeled)") + "##" + std::to_string(i);
      const ImVec2 start = ImGui::GetCursorPos();
      if (ImGui::Selectable(label.c_str(), current, 0, ImVec2(0, kThumbRow))) open(e.path);
      const ImVec2 end = ImGui::GetCursorPos();
      // The thumbnail to the right of the name, once the background index has loaded the mesh.
      if (ImGui::IsItemVisible() && db.ready()) {
        if (const auto* entry = db.database()->find(e.path); entry && entry->mesh) {
          const GLuint tex = thumbnail("m:" + e.path.string(), entry->mesh, nullptr);
          if (tex) {
            ImGui::SetCursorPos(ImVec2(ImGui::GetWindowContentRegionMax().x - kThumbRow, start.y));
            thumb_image(tex, kThumbRow);
            ImGui::SetCursorPos(end);
          }
        }
      }
    }
    if (scan_.entries.empty()) ImGui::TextDisabled("no meshes (.off .obj .ply .stl)");
    ImGui::EndChild();

    ImGui::Separator();
    if (ImGui::Button("Front")) reset_camera(render::View::front);
    ImGui::SameLine();
    if (ImGui::Button("Side")) reset_camera(render::View::side);
    ImGui::SameLine();
    if (ImGui::Button("Top")) reset_camera(render::View::top);
    ImGui::SameLine();
    if (ImGui::Button("Iso")) reset_camera(render::View::iso);
    bool flat = draw_.shading == render::Shading::flat;
    if (ImGui::Checkbox("Flat", &flat)) draw_.shading = flat ? render::Shading::flat : render::Shading::smooth;
    ImGui::SameLine();
    ImGui::Checkbox("Wire", &draw_.wireframe);
    ImGui::SameLine();
    ImGui::Checkbox("Labels", &label_colors_);
    ImGui::SetNextItemWidth(60.0f);
    const char* up_names[] = {"y", "z", "x"};
    ImGui::Combo("Up axis", &up_axis_, up_names, 3);
    if (db.ready()) {
      const auto& space = db.database()->label_space();
      std::string preview = heat_dim_ < 0 || heat_dim_ >= int(space.size()) ? "off" : space[std::size_t(heat_dim_)];
      ImGui::SetNextItemWidth(150.0f);
      if (ImGui::BeginCombo("Descriptor", preview.c_str())) {
        if (ImGui::Selectable("off", heat_dim_ < 0)) heat_dim_ = -1;
        for (int d = 0; d < int(space.size()); ++d) {
          if (ImGui::Selectable(space[std::size_t(d)].c_str(), heat_dim_ == d)) heat_dim_ = d;
        }
        ImGui::EndCombo();
      }
    }

    ImGui::Separator();
    ImGui::TextUnformatted("Brush");
    float radius = float(session_.brush_radius);
    ImGui::SetNextItemWidth(160.0f);
    if (ImGui::SliderFloat("Radius", &radius, 0.001f, 0.5f, "%.3f", ImGuiSliderFlags_Logarithmic)) {
      session_.brush_radius = radius;
    }
    ImGui::Checkbox("Erase mode (E)", &erase_mode_);
    ImGui::SameLine();
    if (ImGui::Button("Clear")) session_.clear_selection();
    if (session_.has_mesh()) {
      ImGui::Text("%d selected vertices", int(session_.live_selection().size()));
      if (ImGui::Button("Query now")) query_now();
      if (session_.query_running()) {
        ImGui::SameLine();
        ImGui::TextDisabled("querying...");
      }
    }

    ImGui::Separator();
    if (session_.has_mesh()) {
      const Mesh& mesh = session_.mesh();
      const std::string edited = "(edited: " + session_.history().current().action + ", not saved)";
      ImGui::Text("%s", session_.mesh_path().empty() ? edited.c_str() : session_.mesh_path().filename().string().c_str());
      ImGui::Text("%d vertices, %d faces", mesh.num_vertices(), mesh.num_faces());
      static char export_path[512] = "graft_export.off";
      ImGui::SetNextItemWidth(180.0f);
      ImGui::InputText("##export", export_path, sizeof export_path);
      ImGui::SameLine();
      if (ImGui::Button("Export")) {
        try {
          session_.export_mesh(export_path);
          set_status(std::string("exported ") + export_path, false);
        } catch (const std::exception& e) {
          set_status(e.what(), true);
        }
      }
      draw_labeling(mesh);
      if (mesh.has_labels()) {
        ImGui::BeginChild("labels", ImVec2(0, 0), false);
        const auto& names = mesh.label_names();
        for (std::size_t k = 0; k < names.size(); ++k) {
          ImGui::ColorButton(("##c" + std::to_string(k)).c_str(), imgui_color(render::label_color(static_cast<int>(k))),
                             ImGuiColorEditFlags_NoTooltip, ImVec2(14, 14));
          ImGui::SameLine();
          // A click chooses the label that "Relabel painted" gives.
          if (ImGui::Selectable(names[k].c_str(), relabel_choice_ == names[k])) relabel_choice_ = names[k];
        }
        ImGui::EndChild();
      }
    } else {
      ImGui::TextDisabled("click a mesh to show it");
    }
    ImGui::End();
  }

  // Learned labels for an unlabeled mesh (or new ones for a labeled one), and the brush
  // correction: paint faces, choose a label in the list, "Relabel painted".
  void draw_labeling(const Mesh& mesh) {
    ImGui::SetNextItemWidth(180.0f);
    ImGui::InputTextWithHint("##model", "model (empty: learn)", label_model_, sizeof label_model_);
    if (ImGui::IsItemHovered()) {
      ImGui::SetTooltip("a model from `graft label train`; empty: learn from the labeled meshes of this mesh's database folder");
    }
    ImGui::SameLine();
    if (session_.labeling_running()) {
      ImGui::ProgressBar(session_.labeling_progress(), ImVec2(-1, 0), session_.labeling_stage().c_str());
    } else if (ImGui::Button(mesh.has_labels() ? "Relabel" : "Label")) {
      start_labeling(label_model_);
    }
    if (mesh.has_labels()) {
      // By name only: Mesh::labels() would copy every face's label each frame.
      const auto& names = mesh.label_names();
      const bool known = std::any_of(names.begin(), names.end(), [&](const std::string& n) {
        return label_key(n) == label_key(relabel_choice_);
      });
      if (!known) relabel_choice_ = names.front();
      const bool can = !session_.live_selection().empty();
      if (!can) ImGui::BeginDisabled();
      if (ImGui::Button(("Relabel painted as " + relabel_choice_).c_str())) relabel(relabel_choice_);
      if (!can) ImGui::EndDisabled();
    }
  }

  void start_labeling(const std::string& model) {
    try {
      session_.start_labeling(model);
      set_status("labeling " + (session_.mesh_path().empty() ? std::string("the mesh") : session_.mesh_path().filename().string()) +
                     (model.empty() ? " from the database's labeled meshes" : " with " + model),
                 false);
    } catch (const std::exception& e) {
      set_status(e.what(), true);
    }
  }

  void report_labeling() {
    if (!session_.labeling_error().empty()) {
      set_status("labeling: " + session_.labeling_error(), true);
      return;
    }
    set_status("labeled " + std::to_string(session_.mesh().num_faces()) + " faces with " +
                   std::to_string(session_.mesh().label_names().size()) + " labels",
               false);
  }

  void relabel(const std::string& name) {
    try {
      session_.relabel_selection(name);
      set_status("relabeled the painted faces as " + name, false);
    } catch (const std::exception& e) {
      set_status(e.what(), true);
    }
  }

  void draw_right_panel() {
    ImGuiIO& io = ImGui::GetIO();
    ImGui::SetNextWindowPos(ImVec2(io.DisplaySize.x - kRightWidth, 0));
    ImGui::SetNextWindowSize(ImVec2(kRightWidth, io.DisplaySize.y - kStatusHeight));
    ImGui::Begin("Results", nullptr,
                 ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse |
                     ImGuiWindowFlags_NoTitleBar | ImGuiWindowFlags_NoSavedSettings | kPanelFlags);
    ImGui::TextUnformatted("Retrieved regions");
    // Each region is sized like the painted share of its mesh, times this factor: precise keeps
    // the most similar core, loose takes in more around it. Requeries when released.
    float scale = float(session_.answer.scale);
    ImGui::SetNextItemWidth(150.0f);
    ImGui::SliderFloat("precise - loose", &scale, float(kMinAnswerScale), float(kMaxAnswerScale), "%.2fx",
                       ImGuiSliderFlags_Logarithmic);
    session_.answer.scale = scale;
    if (ImGui::IsItemDeactivatedAfterEdit()) query_now();
    const auto& results = session_.results();
    ImGui::BeginChild("results", ImVec2(0, ImGui::GetContentRegionAvail().y * 0.45f), true);
    if (results) {
      if (!results->error.empty()) ImGui::TextColored(ImVec4(0.78f, 0.1f, 0.08f, 1.0f), "%s", results->error.c_str());
      for (std::size_t i = 0; i < results->hits.size(); ++i) {
        const auto& h = results->hits[i];
        const std::string text = result_row(i, h) + "##r" + std::to_string(i);
        const ImVec2 start = ImGui::GetCursorPos();
        if (ImGui::Selectable(text.c_str(), session_.picked() == int(i), 0, ImVec2(0, kThumbRow))) session_.pick_result(int(i));
        const ImVec2 end = ImGui::GetCursorPos();
        // The retrieved region in magenta on its mesh, to the right.
        if (ImGui::IsItemVisible()) {
          const auto& entry = session_.database().database()->entries()[static_cast<std::size_t>(h.entry)];
          if (const GLuint tex = thumbnail("r:" + std::to_string(results_generation_) + ":" + std::to_string(i),
                                           entry.mesh, &h.vertices)) {
            ImGui::SetCursorPos(ImVec2(ImGui::GetWindowContentRegionMax().x - kThumbRow, start.y));
            thumb_image(tex, kThumbRow);
            ImGui::SetCursorPos(end);
          }
        }
      }
      if (results->hits.empty() && results->error.empty()) ImGui::TextDisabled("nothing matches");
    } else {
      ImGui::TextDisabled("paint on the mesh to query");
    }
    ImGui::EndChild();

    draw_ellipsoid();

    ImGui::Separator();
    ImGui::TextUnformatted("Swap");
    float e = float(swap_params_.elasticity), o = float(swap_params_.overlap);
    ImGui::SetNextItemWidth(150.0f);
    if (ImGui::SliderFloat("Elasticity", &e, 0.0f, 1.0f)) swap_params_.elasticity = e;
    ImGui::SetNextItemWidth(150.0f);
    ImGui::SliderInt("Iterations", &swap_params_.iterations, 0, 50);
    ImGui::SetNextItemWidth(150.0f);
    if (ImGui::SliderFloat("Overlap", &o, 0.0f, 1.0f)) swap_params_.overlap = o;
    if (session_.swap_running()) {
      ImGui::TextDisabled("swapping %c", "|/-\\"[int(ImGui::GetTime() * 8.0) % 4]);
    } else if (ImGui::Button("Swap")) {
      start_swap();
    }
    if (session_.swap_preview()) {
      ImGui::SameLine();
      if (ImGui::Button("Accept")) {
        session_.accept_swap();
        set_status("swap accepted", false);
      }
      ImGui::SameLine();
      if (ImGui::Button("Cancel")) session_.cancel_swap();
    }

    ImGui::Separator();
    ImGui::TextUnformatted("History");
    ImGui::SameLine();
    if (ImGui::SmallButton("Undo")) undo();
    ImGui::SameLine();
    if (ImGui::SmallButton("Redo")) redo();
    ImGui::BeginChild("history", ImVec2(0, 0), true);
    const auto& entries = session_.history().entries();
    for (std::size_t i = 0; i < entries.size(); ++i) {
      const bool current = int(i) == session_.history().position();
      const bool future = int(i) > session_.history().position();
      if (future) ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(0.55f, 0.55f, 0.55f, 1.0f));
      const std::string text = history_row(i) + "##h" + std::to_string(i);
      if (ImGui::Selectable(text.c_str(), current)) session_.goto_history(int(i));
      if (future) ImGui::PopStyleColor();
    }
    ImGui::EndChild();
    ImGui::End();
  }

  void draw_help() {
    if (!show_help_) return;
    ImGuiIO& io = ImGui::GetIO();
    ImGui::SetNextWindowPos(ImVec2(io.DisplaySize.x * 0.5f, io.DisplaySize.y * 0.4f), ImGuiCond_Always, ImVec2(0.5f, 0.5f));
    ImGui::Begin("Shortcuts", &show_help_, ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoSavedSettings);
    const char* rows[][2] = {{"left drag on mesh", "paint"},        {"shift / right drag", "erase"},
                             {"E", "toggle erase mode"},             {"[  ]  or ctrl+wheel", "brush radius"},
                             {"left drag off mesh", "orbit"},        {"middle / alt drag", "pan"},
                             {"wheel", "zoom"},                      {"F", "frame the mesh"},
                             {"Ctrl+Z", "undo"},                     {"Ctrl+Shift+Z, Ctrl+Y", "redo"},
                             {"Esc", "cancel the swap preview"},     {"F1 or ?", "this help"},
                             {"Ctrl+Q", "quit"}};
    for (const auto& r : rows) {
      ImGui::TextUnformatted(r[0]);
      ImGui::SameLine(170.0f);
      ImGui::TextDisabled("%s", r[1]);
    }
    ImGui::End();
  }

  void draw_status_bar() {
    ImGuiIO& io = ImGui::GetIO();
    ImGui::SetNextWindowPos(ImVec2(0, io.DisplaySize.y - kStatusHeight));
    ImGui::SetNextWindowSize(ImVec2(io.DisplaySize.x, kStatusHeight));
    ImGui::PushStyleVar(ImGuiStyleVar_WindowPadding, ImVec2(8, 5));
    ImGui::Begin("status", nullptr,
                 ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoSavedSettings | kPanelFlags);
    if (status_is_error_) {
      ImGui::TextColored(ImVec4(0.78f, 0.1f, 0.08f, 1.0f), "error: %s", status_.c_str());
    } else {
      ImGui::TextUnformatted(status_.c_str());
    }
    if (hover_face_ >= 0 && session_.has_mesh() && hover_face_ < session_.mesh().num_faces()) {
      const Mesh& m = session_.mesh();
      const int label = m.has_labels() ? m.face_label(hover_face_) : -1;
      std::string text = "face " + std::to_string(hover_face_);
      if (label >= 0) text += "  " + m.label_names()[static_cast<std::size_t>(label)];
      ImGui::SameLine(std::max(ImGui::GetCursorPosX() + 20.0f, io.DisplaySize.x - 260.0f));
      ImGui::TextDisabled("%s", text.c_str());
    }
    ImGui::End();
    ImGui::PopStyleVar();
  }

  void new_frame() {
    ImGui_ImplOpenGL3_NewFrame();
    if (surface_.window) {
      ImGui_ImplGlfw_NewFrame();
      // ImGui 1.86's GLFW backend reads the cursor only while the window has the focus; hover
      // and painting should follow the cursor anyway (also without a window manager).
      if (!glfwGetWindowAttrib(surface_.window, GLFW_FOCUSED)) {
        double cx = 0, cy = 0;
        glfwGetCursorPos(surface_.window, &cx, &cy);
        int ww = 0, wh = 0;
        glfwGetWindowSize(surface_.window, &ww, &wh);
        if (cx >= 0 && cy >= 0 && cx < ww && cy < wh) ImGui::GetIO().MousePos = ImVec2(float(cx), float(cy));
      }
    } else {
      ImGuiIO& io = ImGui::GetIO();
      io.DisplaySize = ImVec2(float(surface_.width), float(surface_.height));
      io.DisplayFramebufferScale = ImVec2(1.0f, 1.0f);
      io.DeltaTime = 1.0f / 60.0f;
      io.MousePos = ImVec2(-FLT_MAX, -FLT_MAX);
    }
    ImGui::NewFrame();
  }

  void draw_frame() {
    if (session_.database().poll()) {
      set_status("database indexed: " + std::to_string(session_.database().database()->num_labeled()) + " labeled meshes",
                 false);
      heat_key_ = -2;
    }
    if (!session_.database().error().empty() && !index_error_shown_) {
      index_error_shown_ = true;
      set_status(session_.database().error(), true);
    }
    handle_drops();
    if (session_.poll_swap()) report_swap();
    if (session_.poll_labeling()) report_labeling();
    if (session_.poll_query()) {
      ++results_generation_;
      thumbs_->drop("r:");
      const auto& r = *session_.results();
      if (r.error.empty()) {
        std::string text = std::to_string(r.hits.size()) + " regions retrieved (" + std::to_string(int(r.ms)) + " ms)";
        if (r.meshes_without > 0) {
          text += "; " + std::to_string(r.meshes_without) + " meshes have none of the painted labels";
        }
        set_status(text, false);
      } else {
        set_status("query: " + r.error, true);
      }
    }
    // With --save-session the session is saved after every change of the history (atomic).
    if (!options_.session_out.empty() && session_.has_mesh()) {
      const std::string key = std::to_string(session_.history().entries().size()) + ":" +
                              std::to_string(session_.history().position());
      if (key != autosave_key_) {
        autosave_key_ = key;
        save_session(options_.session_out);
      }
    }
    sync_drawables();
    new_frame();
    if (surface_.window) {
      handle_keys();
      handle_mouse();
    }
    draw_panel();
    draw_right_panel();
    draw_help();
    draw_status_bar();
    ImGui::Render();
    sync_drawables();
    // Thumbnails asked for by this frame's lists: a few per frame in the window (the UI stays
    // smooth while a long list fills in), all at once in scripts (screenshots are repeatable).
    if (thumb_up_ != up_axis_ || thumb_labels_ != label_colors_) {
      thumbs_->drop();
      thumb_up_ = up_axis_;
      thumb_labels_ = label_colors_;
    }
    thumbs_->render_pending(*renderer_, camera_, options_.replay.empty() ? 2 : -1);

    int fw = 0, fh = 0, ww = 0, wh = 0;
    surface_.framebuffer_size(fw, fh);
    surface_.window_size(ww, wh);
    const float sx = static_cast<float>(fw) / static_cast<float>(std::max(ww, 1));
    const float sy = static_cast<float>(fh) / static_cast<float>(std::max(wh, 1));
    if (surface_.target) {
      surface_.target->bind();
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
    float vx, vy, vw, vh;
    view_rect(vx, vy, vw, vh);
    render::Viewport vp;
    vp.x = static_cast<int>(vx * sx);
    vp.y = static_cast<int>(kStatusHeight * sy);
    vp.width = std::max(1, static_cast<int>(vw * sx));
    vp.height = std::max(1, static_cast<int>(vh * sy));
    // The 3D view is drawn only when something in it changed since the last frame; a frame
    // that changes nothing in it (the UI alone moved) copies the picture kept from before.
    const GLuint surface_fbo = surface_.target ? surface_.target->framebuffer() : 0;
    const std::vector<double> key = view_key(vp);
    const bool still = key == view_key_;
    view_key_ = key;
    const std::vector<render::Viewport> view_rects = {vp};
    if (!(still && view_cache_->restore(surface_fbo, fw, fh, view_rects))) {
      view_cache_->drop();
      draw_view(vp, surface_fbo, fw, fh);
      // Unchanged for two frames running (not while orbiting or painting): keep the picture.
      if (still) view_cache_->store(surface_fbo, fw, fh, view_rects);
    }
    draw_ui(vx, vy, vw, vh, vp, fw, fh, surface_fbo);
  }

  // ImGui's picture, or, when its draw lists are byte for byte those of the last frame and all
  // of them are clipped to outside the 3D view (x, y, w, h in ImGui's coordinates; `vp` in the
  // framebuffer's), the pixels around the view copied from the frame before: ImGui touches no
  // pixel outside its clip rectangles, so they are the same picture.
  void draw_ui(float x, float y, float w, float h, const render::Viewport& vp, int fw, int fh, GLuint fbo) {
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
        if (c.z > x && c.x < x + w && c.w > y && c.y < y + h) outside = false;
      }
    }
    const bool same = outside && ui_bytes_ == last_ui_bytes_;
    std::swap(ui_bytes_, last_ui_bytes_);
    const std::vector<render::Viewport> around = render::rects_around(vp, fw, fh);
    if (same && ui_cache_->restore(fbo, fw, fh, around)) return;
    ui_cache_->drop();
    ImGui_ImplOpenGL3_RenderDrawData(data);
    if (same) ui_cache_->store(fbo, fw, fh, around);
  }

  // Everything that decides the 3D view's picture, as numbers.
  std::vector<double> view_key(const render::Viewport& vp) const {
    std::vector<double> k = {double(vp.x), double(vp.y), double(vp.width), double(vp.height),
                             source_ ? double(source_->revision()) : 0.0, target_ ? double(target_->revision()) : 0.0};
    auto add_camera = [&](const render::OrbitCamera& c) {
      k.insert(k.end(), {c.target.x, c.target.y, c.target.z, c.distance, c.yaw, c.pitch, c.fov_y, c.scene_radius});
    };
    add_camera(camera_);
    if (target_) add_camera(target_camera_);
    const render::DrawOptions& o = draw_;
    k.insert(k.end(), {double(o.shading), double(o.color_mode), double(o.show_overlay), double(o.wireframe),
                       double(o.wire_width), double(o.background), double(o.scalar_range.has_value()),
                       o.scalar_range ? o.scalar_range->x : 0.0, o.scalar_range ? o.scalar_range->y : 0.0});
    for (const render::Rgb8& c : {o.base_color, o.wire_color, renderer_->background_top, renderer_->background_bottom}) {
      k.insert(k.end(), {double(c[0]), double(c[1]), double(c[2])});
    }
    return k;
  }

  void draw_view(const render::Viewport& vp, GLuint fbo, int fw, int fh) {
    try {
      // The gradient behind the meshes changes only with the viewport, so it is drawn once and
      // then copied in first (drawn, it costs about a ninth of a 100k-triangle frame on
      // llvmpipe, even where the mesh covers it); the meshes then go over it.
      bool background = draw_.background;
      if (background) {
        const std::vector<render::Viewport> rects = {vp};
        const std::array<int, 6> colors = {renderer_->background_top[0],    renderer_->background_top[1],
                                           renderer_->background_top[2],    renderer_->background_bottom[0],
                                           renderer_->background_bottom[1], renderer_->background_bottom[2]};
        if (colors != background_colors_ || !background_cache_->restore(fbo, fw, fh, rects)) {
          renderer_->draw_background(vp);
          background_cache_->store(fbo, fw, fh, rects);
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
        renderer_->draw(*source_, camera_, left, o);
        o.color_mode = render::ColorMode::colors;
        renderer_->draw(*target_, target_camera_, right, o);
      } else if (source_) {
        render::DrawOptions o = draw_;
        o.clear_depth = false;  // the whole frame's depth was cleared above
        o.background = background;
        renderer_->draw(*source_, camera_, vp, o);
      } else if (background) {
        renderer_->draw_background(vp);
      }
    } catch (const std::exception& e) {
      set_status(e.what(), true);
      view_key_.clear();  // drawn again next frame
    }
  }

 public:
  render::Image read_frame() {
    int fw = 0, fh = 0;
    surface_.framebuffer_size(fw, fh);
    if (surface_.target) return surface_.target->read_image();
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

 private:
  void save_screenshot(const fs::path& path) { render::write_png(read_frame(), path); }

  static constexpr char kUpAxes[3] = {'y', 'z', 'x'};

  RenderSurface surface_;
  GuiOptions options_;
  Settings settings_;
  Session session_;
  std::unique_ptr<render::Renderer> renderer_;
  std::unique_ptr<render::PictureCache> view_cache_ = std::make_unique<render::PictureCache>();
  std::vector<double> view_key_;  // what the last frame's 3D view showed (view_key)
  std::unique_ptr<render::PictureCache> ui_cache_ = std::make_unique<render::PictureCache>();
  std::unique_ptr<render::PictureCache> background_cache_ = std::make_unique<render::PictureCache>();
  std::array<int, 6> background_colors_ = {-1, -1, -1, -1, -1, -1};  // what background_cache_ holds
  std::vector<unsigned char> ui_bytes_, last_ui_bytes_;  // this and the last frame's ImGui draw lists
  std::unique_ptr<render::DrawableMesh> source_, target_;
  const Mesh* source_mesh_ = nullptr;
  int source_up_ = -1;
  bool source_labels_ = true;
  std::string overlay_key_, target_key_, autosave_key_;
  const void* target_ptr_ = nullptr;
  int heat_dim_ = -1, heat_key_ = -2;
  render::OrbitCamera camera_, target_camera_;
  std::optional<render::OrbitCamera> saved_camera_;
  render::DrawOptions draw_;
  SwapParams swap_params_;
  bool label_colors_ = true;
  int up_axis_ = 0;
  int drag_button_ = -1;
  bool painting_ = false, erase_mode_ = false, show_help_ = false, quit_ = false, index_error_shown_ = false;
  int hover_face_ = -1;
  std::vector<int> brush_preview_;
  std::string database_text_;
  fs::path picker_dir_;
  std::unique_ptr<Thumbnails> thumbs_;
  int results_generation_ = 0, thumb_up_ = -1;
  bool thumb_labels_ = true;
  DatabaseScan scan_;
  std::string status_;
  bool status_is_error_ = false;
  char label_model_[512] = "";
  std::string relabel_choice_;
};

void setup_imgui_style() {
  ImGui::StyleColorsLight();
  ImGuiStyle& style = ImGui::GetStyle();
  style.WindowRounding = 0.0f;
  style.FrameRounding = 3.0f;
  style.WindowBorderSize = 0.0f;
}

// Headless: an OSMesa context, a framebuffer of the window's size and ImGui without GLFW.
class HeadlessSession {
 public:
  explicit HeadlessSession(const GuiOptions& options) {
    context_ = std::make_unique<render::OffscreenContext>();
    target_ = std::make_unique<render::RenderTarget>();
    target_->resize(options.width, options.height, 0);
    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGui::GetIO().IniFilename = nullptr;
    setup_imgui_style();
    ImGui_ImplOpenGL3_Init("#version 330 core");
  }
  ~HeadlessSession() {
    ImGui_ImplOpenGL3_Shutdown();
    ImGui::DestroyContext();
    target_.reset();
  }
  render::RenderTarget* target() { return target_.get(); }

 private:
  std::unique_ptr<render::OffscreenContext> context_;
  std::unique_ptr<render::RenderTarget> target_;
};

// Owns GLFW, the window and ImGui; tears them down in order whatever happens.
class WindowSession {
 public:
  explicit WindowSession(const GuiOptions& options) {
    glfwSetErrorCallback(on_glfw_error);
    if (!glfwInit()) {
      throw std::runtime_error("cannot open a window (no display): " +
                               (g_glfw_error.empty() ? std::string("GLFW could not start") : g_glfw_error));
    }
    glfw_ = true;
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 3);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 3);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    // No multisampling in the window: on llvmpipe 4x costs about 2x the frame time (bench/render_bench.cpp).
    glfwWindowHint(GLFW_SAMPLES, 0);
    window_ = glfwCreateWindow(options.width, options.height, "Graft", nullptr, nullptr);
    if (!window_) {
      throw std::runtime_error("cannot open a window: " +
                               (g_glfw_error.empty() ? std::string("no OpenGL 3.3 core context") : g_glfw_error));
    }
    glfwMakeContextCurrent(window_);
    pin_gl_driver();
    glfwSwapInterval(1);
    render::load_gl(glfwGetProcAddress, "GLFW");
    IMGUI_CHECKVERSION();
    ImGui::CreateContext();
    ImGui::GetIO().IniFilename = nullptr;  // no imgui.ini in the working folder
    setup_imgui_style();
    imgui_ = true;
    glfwSetKeyCallback(window_, on_key);  // before ImGui's own, which chains to it
    glfwSetDropCallback(window_, on_drop);
    ImGui_ImplGlfw_InitForOpenGL(window_, true);
    ImGui_ImplOpenGL3_Init("#version 330 core");
    backends_ = true;
  }

  ~WindowSession() {
    if (backends_) {
      ImGui_ImplOpenGL3_Shutdown();
      ImGui_ImplGlfw_Shutdown();
    }
    if (imgui_) ImGui::DestroyContext();
    if (window_) glfwDestroyWindow(window_);
    if (glfw_) glfwTerminate();
  }

  GLFWwindow* window() const { return window_; }

 private:
  bool glfw_ = false, imgui_ = false, backends_ = false;
  GLFWwindow* window_ = nullptr;
};

RenderSurface headless_surface(HeadlessSession& session, const GuiOptions& options) {
  RenderSurface surface;
  surface.target = session.target();
  surface.width = options.width;
  surface.height = options.height;
  return surface;
}

}  // namespace

int run_gui(const GuiOptions& options) {
  if (options.headless) {
    if (options.replay.empty()) throw InputError("--headless needs --replay SCRIPT");
    HeadlessSession session(options);
    ViewerApp app(headless_surface(session, options), options);
    return app.run();
  }
  GuiOptions opts = options;
  Settings settings;
  if (opts.remember) {
    std::string warning;
    settings = load_settings(settings_path(), &warning);
    if (!warning.empty()) std::cerr << "graft: warning: " << warning << std::endl;
    std::error_code ec;
    if (!opts.database_given && !settings.database.empty() && fs::is_directory(settings.database, ec)) {
      opts.database = settings.database;
    }
    if (!opts.size_given) {
      opts.width = settings.window_width;
      opts.height = settings.window_height;
    }
  }
  WindowSession session(opts);
  if (opts.remember && settings.window_x >= 0 && settings.window_y >= 0) {
    glfwSetWindowPos(session.window(), settings.window_x, settings.window_y);
  }
  RenderSurface surface;
  surface.window = session.window();
  ViewerApp app(surface, opts, settings);
  return app.run();
}

void bench_frames(const GuiOptions& options, const std::function<void(const std::function<void()>& frame)>& time_it,
                  float orbit_radians_per_frame) {
  HeadlessSession session(options);
  ViewerApp app(headless_surface(session, options), options);
  for (int k = 0; k < 3; ++k) app.frame();
  glFinish();
  time_it([&] {
    app.frame(orbit_radians_per_frame);
    glFinish();
  });
}

}  // namespace graft::gui
