#include "app/gui/window.hpp"

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <backends/imgui_impl_glfw.h>
#include <backends/imgui_impl_opengl3.h>
#include <imgui.h>

#if defined(__SANITIZE_ADDRESS__)
#include <dlfcn.h>
#include <link.h>
#endif

#include <stdexcept>
#include <string>

#include "app/gui/input.hpp"

namespace graft::gui {
namespace {

// GLFW reports errors through one process-wide callback that carries no window (it also reports
// glfwInit's failure, before there is one), so the last message waits here for the thrower.
std::string g_glfw_error;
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

void setup_imgui_style() {
  ImGui::StyleColorsLight();
  ImGuiStyle& style = ImGui::GetStyle();
  style.WindowRounding = 0.0f;
  style.FrameRounding = 3.0f;
  style.WindowBorderSize = 0.0f;
}

}  // namespace
}  // namespace graft::gui

// Read by LeakSanitizer's runtime in sanitized builds; an unused function otherwise.
// NOLINTNEXTLINE(bugprone-reserved-identifier): the name is the runtime's, not ours to choose.
extern "C" const char* __lsan_default_suppressions() {
  return "leak:libOSMesa.so\nleak:swrast_dri.so\nleak:libGLX_mesa.so\nleak:libX11.so\n";
}

namespace graft::gui {

void RenderSurface::window_size(int& w, int& h) const {
  if (window) {
    glfwGetWindowSize(window, &w, &h);
  } else {
    w = width;
    h = height;
  }
}

void RenderSurface::framebuffer_size(int& w, int& h) const {
  if (window) {
    glfwGetFramebufferSize(window, &w, &h);
  } else {
    w = width;
    h = height;
  }
}

HeadlessSession::HeadlessSession(const GuiOptions& options) : width_(options.width), height_(options.height) {
  context_ = std::make_unique<render::OffscreenContext>();
  target_ = std::make_unique<render::RenderTarget>();
  target_->resize(options.width, options.height, 0);
  IMGUI_CHECKVERSION();
  ImGui::CreateContext();
  ImGui::GetIO().IniFilename = nullptr;
  setup_imgui_style();
  ImGui_ImplOpenGL3_Init("#version 330 core");
}

HeadlessSession::~HeadlessSession() {
  ImGui_ImplOpenGL3_Shutdown();
  ImGui::DestroyContext();
  target_.reset();
}

RenderSurface HeadlessSession::surface() const {
  RenderSurface surface;
  surface.target = target_.get();
  surface.width = width_;
  surface.height = height_;
  return surface;
}

WindowSession::WindowSession(const GuiOptions& options) {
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
  // No multisampling in the window: on llvmpipe it costs a large share of the frame
  // (bench/render_bench.cpp measures it).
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
  install_input_callbacks(window_);  // before ImGui's own, which chain to them
  ImGui_ImplGlfw_InitForOpenGL(window_, true);
  ImGui_ImplOpenGL3_Init("#version 330 core");
  backends_ = true;
}

WindowSession::~WindowSession() {
  if (backends_) {
    ImGui_ImplOpenGL3_Shutdown();
    ImGui_ImplGlfw_Shutdown();
  }
  if (imgui_) ImGui::DestroyContext();
  if (window_) glfwDestroyWindow(window_);
  if (glfw_) glfwTerminate();
}

RenderSurface WindowSession::surface() const {
  RenderSurface surface;
  surface.window = window_;
  return surface;
}

}  // namespace graft::gui
