#include "app/gui/input.hpp"

// glad first: it must see no other OpenGL header before it.
#include "render/gl.hpp"
#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <imgui.h>

#include <cmath>
#include <optional>

#include "app/gui/app.hpp"

namespace graft::gui {
namespace {

InputQueue* queue_of(GLFWwindow* window) { return static_cast<InputQueue*>(glfwGetWindowUserPointer(window)); }

void on_drop(GLFWwindow* window, int count, const char** paths) {
  InputQueue* queue = queue_of(window);
  for (int i = 0; queue && i < count; ++i) queue->drop(paths[i]);
}

void on_key(GLFWwindow* window, int key, int, int action, int mods) {
  InputQueue* queue = queue_of(window);
  if (queue && (action == GLFW_PRESS || action == GLFW_REPEAT)) queue->press({key, mods, action == GLFW_REPEAT});
}

}  // namespace

void InputQueue::attach(GLFWwindow* window) {
  if (window) glfwSetWindowUserPointer(window, this);
}

void install_input_callbacks(GLFWwindow* window) {
  glfwSetKeyCallback(window, on_key);
  glfwSetDropCallback(window, on_drop);
}

void handle_keys(App& app) {
  ImGuiIO& io = ImGui::GetIO();
  const std::vector<InputQueue::KeyPress> presses = app.input.take_keys();
  if (io.WantTextInput) return;
  for (const InputQueue::KeyPress& k : presses) {
    const bool ctrl = (k.mods & GLFW_MOD_CONTROL) != 0, shift = (k.mods & GLFW_MOD_SHIFT) != 0;
    const bool first = !k.repeat;
    if (ctrl && k.key == GLFW_KEY_Z && first) {
      if (shift) {
        app.redo();
      } else {
        app.undo();
      }
    }
    if (ctrl && k.key == GLFW_KEY_Y && first) app.redo();
    if (k.key == GLFW_KEY_LEFT_BRACKET) app.session.brush_radius /= 1.15;
    if (k.key == GLFW_KEY_RIGHT_BRACKET) app.session.brush_radius *= 1.15;
    if (first && (k.key == GLFW_KEY_F1 || (shift && k.key == GLFW_KEY_SLASH))) app.ui.show_help = !app.ui.show_help;
    if (!ctrl && first && k.key == GLFW_KEY_E) app.ui.erase_mode = !app.ui.erase_mode;
    if (!ctrl && first && k.key == GLFW_KEY_F) app.scene->reset_camera(render::View::iso);
    if (first && k.key == GLFW_KEY_ESCAPE) app.session.cancel_swap();
    if (ctrl && first && k.key == GLFW_KEY_Q && app.surface.window) glfwSetWindowShouldClose(app.surface.window, 1);
  }
}

void handle_mouse(App& app) {
  ImGuiIO& io = ImGui::GetIO();
  Scene& scene = *app.scene;
  DragState& drag = app.drag;
  const Rect view = scene.source_rect();
  const ImVec2 m = io.MousePos;
  const bool inside = view.contains(m.x, m.y);
  if (!io.WantCaptureMouse && inside) {
    for (int b = 0; b < 3; ++b) {
      if (ImGui::IsMouseClicked(b)) drag.button = b;
    }
    if (io.MouseWheel != 0.0f) {
      if (io.KeyCtrl) {
        app.session.brush_radius *= std::pow(1.1, double(io.MouseWheel));
      } else {
        scene.camera().zoom(std::pow(0.88f, io.MouseWheel));
      }
    }
  }
  app.ui.hover_face = -1;
  std::optional<select::SurfacePoint> under;
  if (inside && !io.WantCaptureMouse) under = app.pick_at(m.x, m.y);
  // Left drag on the surface paints (erases with shift or in erase mode); right drag erases;
  // left drag off the surface orbits, middle drag or alt-drag pans.
  if (drag.button >= 0 && ImGui::IsMouseClicked(drag.button)) {
    drag.painting = (drag.button == 0 || drag.button == 1) && under.has_value() && !io.KeyAlt;
    if (drag.painting) app.session.begin_stroke(drag.button == 1 || io.KeyShift || app.ui.erase_mode);
  }
  if (drag.button >= 0 && !ImGui::IsMouseDown(drag.button)) {
    drag.button = -1;
    if (drag.painting) {
      drag.painting = false;
      app.session.end_stroke();
      app.after_stroke();
    }
  }
  if (drag.button >= 0) {
    if (drag.painting) {
      if (under) app.session.dab(*under, app.session.brush_radius);
    } else {
      const ImVec2 d = io.MouseDelta;
      if (drag.button == 2 || io.KeyAlt || drag.button == 1) {
        scene.camera().pan(d.x, d.y, view.h);
      } else {
        scene.camera().orbit(-d.x * 0.008f, d.y * 0.008f);
      }
    }
  }
  app.ui.brush_preview.clear();
  if (under && app.session.has_mesh()) {
    app.ui.brush_preview = select::brush_disk(app.session.mesh(), *under, app.session.brush_radius);
  }
}

}  // namespace graft::gui
