#pragma once
// Keyboard, mouse and drops: what GLFW reports, queued per window, and what the application
// makes of it each frame (shortcuts, painting, orbiting, panning, zooming).
#include <string>
#include <utility>
#include <vector>

struct GLFWwindow;

namespace graft::gui {

class App;

// Key presses and dropped paths as GLFW reports them, consumed once per frame. ImGui 1.86
// (Debian 12) only keeps the key state, so a press and release within one frame (a quick tap,
// or xdotool's `key`) would never be seen by IsKeyPressed; the queue keeps every press.
class InputQueue {
 public:
  struct KeyPress {
    int key = 0;
    int mods = 0;
    bool repeat = false;
  };
  // Makes this queue the one `window`'s callbacks fill (nullptr: none); see
  // install_input_callbacks.
  void attach(GLFWwindow* window);
  void press(const KeyPress& k) { keys_.push_back(k); }
  void drop(std::string path) { drops_.push_back(std::move(path)); }
  std::vector<KeyPress> take_keys() { return std::exchange(keys_, {}); }
  std::vector<std::string> take_drops() { return std::exchange(drops_, {}); }

 private:
  std::vector<KeyPress> keys_;
  std::vector<std::string> drops_;
};

// The key and drop callbacks of `window`, which fill the InputQueue attached to it (GLFW's
// window user pointer); call before ImGui's backend installs its own, which chain to these.
void install_input_callbacks(GLFWwindow* window);

// A mouse drag in the 3D view: which button started it, and whether it paints.
struct DragState {
  int button = -1;  // -1: no drag
  bool painting = false;
};

// The frame's shortcuts (F1 lists them) and mouse in the 3D view; the window only.
void handle_keys(App& app);
void handle_mouse(App& app);

}  // namespace graft::gui
