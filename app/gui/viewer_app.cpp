#include "app/gui/viewer_app.hpp"

// glad first: it must see no other OpenGL header before it.
#include "render/gl.hpp"
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <imgui.h>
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

#include "app/gui/database_scan.hpp"
#include "app/scene/render_mesh.hpp"
#include "core/mesh/io.hpp"
#include "render/image.hpp"
#include "render/renderer.hpp"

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
constexpr float kStatusHeight = 26.0f;

ImVec4 imgui_color(const render::Rgb8& c) { return ImVec4(c[0] / 255.0f, c[1] / 255.0f, c[2] / 255.0f, 1.0f); }

// The loaded mesh and everything derived from it.
struct LoadedMesh {
  Mesh mesh;
  render::DrawableMesh drawable;
  std::filesystem::path path;
};

class ViewerApp {
 public:
  ViewerApp(GLFWwindow* window, const GuiOptions& options) : window_(window), options_(options) {
    renderer_ = std::make_unique<render::Renderer>();
    database_text_ = options.database.string();
    rescan();
    if (!options.mesh.empty()) load(options.mesh);
  }

  ~ViewerApp() {
    loaded_.reset();  // GL objects go while the context is still current
    renderer_.reset();
  }

  int run() {
    int frame = 0;
    while (!glfwWindowShouldClose(window_)) {
      if (options_.quit_after_frames > 0) {
        glfwPollEvents();
      } else {
        glfwWaitEventsTimeout(1.0 / 30.0);  // idle without spinning; input wakes it at once
      }
      draw_frame();
      ++frame;
      const bool last = options_.quit_after_frames > 0 && frame >= options_.quit_after_frames;
      if (last && !options_.screenshot.empty()) save_screenshot(options_.screenshot);
      glfwSwapBuffers(window_);
      if (last) break;
    }
    return 0;
  }

 private:
  void set_status(std::string text, bool error) {
    status_ = std::move(text);
    status_is_error_ = error;
  }

  void rescan() {
    scan_ = scan_database(database_text_);
    if (!scan_.error.empty()) {
      set_status(scan_.error, true);
    } else {
      set_status(std::to_string(scan_.entries.size()) + " meshes in " + database_text_, false);
    }
  }

  void load(const std::filesystem::path& path) {
    try {
      const auto t0 = std::chrono::steady_clock::now();
      auto next = std::make_unique<LoadedMesh>();
      next->mesh = load_mesh(path);
      next->path = path;
      rebuild_drawable(*next);
      loaded_ = std::move(next);
      hover_.reset();
      reset_camera(render::View::iso);
      const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      std::string text = path.filename().string() + ": " + std::to_string(loaded_->mesh.num_vertices()) +
                         " vertices, " + std::to_string(loaded_->mesh.num_faces()) + " faces, " +
                         (loaded_->mesh.has_labels() ? std::to_string(loaded_->mesh.label_names().size()) + " labels"
                                                     : std::string("unlabeled")) +
                         " (" + std::to_string(static_cast<int>(ms)) + " ms)";
      if (!loaded_->mesh.warnings.empty()) text += "; warning: " + loaded_->mesh.warnings.front();
      set_status(text, false);
    } catch (const std::exception& e) {
      set_status("cannot show " + path.string() + ": " + e.what(), true);
    }
  }

  void rebuild_drawable(LoadedMesh& m) {
    scene::RenderMeshOptions options;
    options.label_colors = label_colors_;
    options.up = kUpAxes[up_axis_];
    m.drawable = render::DrawableMesh(scene::render_mesh_data(m.mesh, options));
  }

  void reset_camera(render::View view) {
    camera_ = render::OrbitCamera();
    camera_.set_view(view);
    if (loaded_) camera_.frame_points(loaded_->drawable.positions(), view_aspect(), 1.15f);
  }

  float view_aspect() const {
    int w = 0, h = 0;
    glfwGetWindowSize(window_, &w, &h);
    const float vw = std::max(1.0f, static_cast<float>(w) - kPanelWidth);
    const float vh = std::max(1.0f, static_cast<float>(h) - kStatusHeight);
    return vw / vh;
  }

  // The 3D view in window coordinates (y down), to the right of the panel, above the status bar.
  void view_rect(float& x, float& y, float& w, float& h) const {
    int ww = 0, wh = 0;
    glfwGetWindowSize(window_, &ww, &wh);
    x = kPanelWidth;
    y = 0.0f;
    w = std::max(1.0f, static_cast<float>(ww) - kPanelWidth);
    h = std::max(1.0f, static_cast<float>(wh) - kStatusHeight);
  }

  void handle_mouse() {
    ImGuiIO& io = ImGui::GetIO();
    float vx, vy, vw, vh;
    view_rect(vx, vy, vw, vh);
    const ImVec2 m = io.MousePos;
    const bool inside = m.x >= vx && m.y >= vy && m.x < vx + vw && m.y < vy + vh;
    if (!io.WantCaptureMouse && inside) {
      for (int b = 0; b < 3; ++b) {
        if (ImGui::IsMouseClicked(b)) drag_button_ = b;
      }
      if (io.MouseWheel != 0.0f) camera_.zoom(std::pow(0.88f, io.MouseWheel));
    }
    if (drag_button_ >= 0 && !ImGui::IsMouseDown(drag_button_)) drag_button_ = -1;
    if (drag_button_ >= 0) {
      const ImVec2 d = io.MouseDelta;
      const bool pan = drag_button_ == 1 || drag_button_ == 2 || io.KeyShift;
      if (pan) {
        camera_.pan(d.x, d.y, vh);
      } else {
        camera_.orbit(-d.x * 0.008f, d.y * 0.008f);
      }
    }
    // What lies under the cursor (the brush will use this).
    hover_.reset();
    if (loaded_ && inside && !io.WantCaptureMouse && drag_button_ < 0) {
      int fw = 0, fh = 0, ww = 0, wh = 0;
      glfwGetFramebufferSize(window_, &fw, &fh);
      glfwGetWindowSize(window_, &ww, &wh);
      const float sx = static_cast<float>(fw) / static_cast<float>(std::max(ww, 1));
      const float sy = static_cast<float>(fh) / static_cast<float>(std::max(wh, 1));
      const int pw = static_cast<int>(vw * sx), ph = static_cast<int>(vh * sy);
      const int px = static_cast<int>((m.x - vx) * sx), py = static_cast<int>((m.y - vy) * sy);
      const render::PickResult pick = renderer_->pick(loaded_->drawable, camera_, pw, ph, px, py);
      if (pick.hit) hover_ = pick;
    }
  }

  void draw_panel() {
    ImGuiIO& io = ImGui::GetIO();
    ImGui::SetNextWindowPos(ImVec2(0, 0));
    ImGui::SetNextWindowSize(ImVec2(kPanelWidth, io.DisplaySize.y - kStatusHeight));
    ImGui::Begin("Graft", nullptr,
                 ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse |
                     ImGuiWindowFlags_NoTitleBar);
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

    const float list_height = std::max(120.0f, ImGui::GetContentRegionAvail().y - 330.0f);
    ImGui::BeginChild("meshes", ImVec2(0, list_height), true);
    for (std::size_t i = 0; i < scan_.entries.size(); ++i) {
      const DatabaseEntry& e = scan_.entries[i];
      const bool current = loaded_ && loaded_->path == e.path;
      std::string label = e.display_name + (e.labeled ? "" : "  (unlabeled)") + "##" + std::to_string(i);
      if (ImGui::Selectable(label.c_str(), current)) load(e.path);
    }
    if (scan_.entries.empty()) ImGui::TextDisabled("no meshes (.off .obj .ply .stl)");
    ImGui::EndChild();

    ImGui::Separator();
    ImGui::TextUnformatted("View");
    if (ImGui::Button("Front")) reset_camera(render::View::front);
    ImGui::SameLine();
    if (ImGui::Button("Side")) reset_camera(render::View::side);
    ImGui::SameLine();
    if (ImGui::Button("Top")) reset_camera(render::View::top);
    ImGui::SameLine();
    if (ImGui::Button("Iso")) reset_camera(render::View::iso);
    bool flat = draw_.shading == render::Shading::flat;
    if (ImGui::Checkbox("Flat shading", &flat)) draw_.shading = flat ? render::Shading::flat : render::Shading::smooth;
    ImGui::SameLine();
    ImGui::Checkbox("Wireframe", &draw_.wireframe);
    bool rebuild = ImGui::Checkbox("Label colors", &label_colors_);
    ImGui::SetNextItemWidth(80.0f);
    const char* up_names[] = {"y", "z", "x"};
    ImGui::SameLine();
    if (ImGui::Combo("Up axis", &up_axis_, up_names, 3)) {
      rebuild = true;
    }
    if (rebuild && loaded_) {
      try {
        rebuild_drawable(*loaded_);
        reset_camera(render::View::iso);
      } catch (const std::exception& e) {
        set_status(e.what(), true);
      }
    }
    ImGui::TextDisabled("drag: orbit, right or shift-drag: pan,");
    ImGui::TextDisabled("wheel: zoom");

    ImGui::Separator();
    if (loaded_) {
      const Mesh& mesh = loaded_->mesh;
      ImGui::Text("%s", loaded_->path.filename().string().c_str());
      ImGui::Text("%d vertices, %d faces", mesh.num_vertices(), mesh.num_faces());
      if (mesh.has_labels()) {
        ImGui::BeginChild("labels", ImVec2(0, 0), false);
        const auto& names = mesh.label_names();
        for (std::size_t k = 0; k < names.size(); ++k) {
          ImGui::ColorButton(("##c" + std::to_string(k)).c_str(), imgui_color(render::label_color(static_cast<int>(k))),
                             ImGuiColorEditFlags_NoTooltip, ImVec2(14, 14));
          ImGui::SameLine();
          ImGui::TextUnformatted(names[k].c_str());
        }
        ImGui::EndChild();
      } else {
        ImGui::TextDisabled("no labels");
      }
    } else {
      ImGui::TextDisabled("click a mesh to show it");
    }
    ImGui::End();
  }

  void draw_status_bar() {
    ImGuiIO& io = ImGui::GetIO();
    ImGui::SetNextWindowPos(ImVec2(0, io.DisplaySize.y - kStatusHeight));
    ImGui::SetNextWindowSize(ImVec2(io.DisplaySize.x, kStatusHeight));
    ImGui::PushStyleVar(ImGuiStyleVar_WindowPadding, ImVec2(8, 5));
    ImGui::Begin("status", nullptr,
                 ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoSavedSettings);
    if (status_is_error_) {
      ImGui::TextColored(ImVec4(0.78f, 0.1f, 0.08f, 1.0f), "error: %s", status_.c_str());
    } else {
      ImGui::TextUnformatted(status_.c_str());
    }
    if (hover_ && loaded_) {
      const int label = loaded_->mesh.has_labels() ? loaded_->mesh.face_label(hover_->face) : -1;
      std::string text = "face " + std::to_string(hover_->face);
      if (label >= 0) text += "  " + loaded_->mesh.label_names()[static_cast<std::size_t>(label)];
      ImGui::SameLine(std::max(ImGui::GetCursorPosX() + 20.0f, io.DisplaySize.x - 260.0f));
      ImGui::TextDisabled("%s", text.c_str());
    }
    ImGui::End();
    ImGui::PopStyleVar();
  }

  void draw_frame() {
    ImGui_ImplOpenGL3_NewFrame();
    ImGui_ImplGlfw_NewFrame();
    ImGui::NewFrame();
    handle_mouse();
    draw_panel();
    draw_status_bar();
    ImGui::Render();

    int fw = 0, fh = 0, ww = 0, wh = 0;
    glfwGetFramebufferSize(window_, &fw, &fh);
    glfwGetWindowSize(window_, &ww, &wh);
    const float sx = static_cast<float>(fw) / static_cast<float>(std::max(ww, 1));
    const float sy = static_cast<float>(fh) / static_cast<float>(std::max(wh, 1));
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glViewport(0, 0, fw, fh);
    glDisable(GL_SCISSOR_TEST);
    glClearColor(0.9f, 0.9f, 0.92f, 1.0f);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    float vx, vy, vw, vh;
    view_rect(vx, vy, vw, vh);
    render::Viewport vp;
    vp.x = static_cast<int>(vx * sx);
    vp.y = static_cast<int>(kStatusHeight * sy);
    vp.width = std::max(1, static_cast<int>(vw * sx));
    vp.height = std::max(1, static_cast<int>(vh * sy));
    try {
      if (loaded_) {
        renderer_->draw(loaded_->drawable, camera_, vp, draw_);
      } else {
        renderer_->draw_background(vp);
      }
    } catch (const std::exception& e) {
      set_status(e.what(), true);
    }
    ImGui_ImplOpenGL3_RenderDrawData(ImGui::GetDrawData());
  }

  void save_screenshot(const std::filesystem::path& path) {
    int fw = 0, fh = 0;
    glfwGetFramebufferSize(window_, &fw, &fh);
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
    render::write_png(image, path);
  }

  static constexpr char kUpAxes[3] = {'y', 'z', 'x'};

  GLFWwindow* window_;
  GuiOptions options_;
  std::unique_ptr<render::Renderer> renderer_;
  std::unique_ptr<LoadedMesh> loaded_;
  render::OrbitCamera camera_;
  render::DrawOptions draw_;
  bool label_colors_ = true;
  int up_axis_ = 0;
  int drag_button_ = -1;
  std::optional<render::PickResult> hover_;
  std::string database_text_;
  DatabaseScan scan_;
  std::string status_;
  bool status_is_error_ = false;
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
    ImGui::StyleColorsLight();
    ImGuiStyle& style = ImGui::GetStyle();
    style.WindowRounding = 0.0f;
    style.FrameRounding = 3.0f;
    style.WindowBorderSize = 0.0f;
    imgui_ = true;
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

}  // namespace

int run_gui(const GuiOptions& options) {
  WindowSession session(options);
  ViewerApp app(session.window(), options);
  return app.run();
}

}  // namespace graft::gui
