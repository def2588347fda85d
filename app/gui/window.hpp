#pragma once
// Where the application's frames go, and what owns the platform around it: a GLFW window with
// ImGui's GLFW and OpenGL backends, or (headless) an OSMesa context with an offscreen target.
#include <memory>

#include "app/gui/settings.hpp"
#include "app/gui/viewer_app.hpp"
#include "render/gl.hpp"
#include "render/offscreen_context.hpp"
#include "render/render_target.hpp"

struct GLFWwindow;

namespace graft::gui {

// A GLFW window, or an OSMesa framebuffer of a fixed size (headless).
struct RenderSurface {
  GLFWwindow* window = nullptr;
  render::RenderTarget* target = nullptr;                          // headless
  int width = kDefaultWindowWidth, height = kDefaultWindowHeight;  // headless size

  // In screen coordinates and in pixels (they differ on high-DPI screens; headless, both are the
  // size).
  void window_size(int& w, int& h) const;
  void framebuffer_size(int& w, int& h) const;
};

// Headless: an OSMesa context, a framebuffer of the window's size and ImGui without GLFW.
class HeadlessSession {
 public:
  explicit HeadlessSession(const GuiOptions& options);
  ~HeadlessSession();
  HeadlessSession(const HeadlessSession&) = delete;
  HeadlessSession& operator=(const HeadlessSession&) = delete;
  RenderSurface surface() const;

 private:
  std::unique_ptr<render::OffscreenContext> context_;
  std::unique_ptr<render::RenderTarget> target_;
  int width_, height_;
};

// Owns GLFW, the window and ImGui; tears them down in order whatever happens. Throws
// std::runtime_error("cannot open a window (no display): ...") when there is no display.
class WindowSession {
 public:
  explicit WindowSession(const GuiOptions& options);
  ~WindowSession();
  WindowSession(const WindowSession&) = delete;
  WindowSession& operator=(const WindowSession&) = delete;
  RenderSurface surface() const;
  GLFWwindow* window() const { return window_; }

 private:
  bool glfw_ = false, imgui_ = false, backends_ = false;
  GLFWwindow* window_ = nullptr;
};

}  // namespace graft::gui
