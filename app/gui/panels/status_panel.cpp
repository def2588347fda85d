#include <imgui.h>

#include <algorithm>

#include "app/gui/app.hpp"
#include "app/gui/layout.hpp"
#include "app/gui/panels/panels.hpp"

namespace graft::gui {

// The last status line (red for an error) and, at the right, the face under the cursor.
void status_bar(App& app) {
  ImGuiIO& io = ImGui::GetIO();
  ImGui::SetNextWindowPos(ImVec2(0, io.DisplaySize.y - kStatusHeight));
  ImGui::SetNextWindowSize(ImVec2(io.DisplaySize.x, kStatusHeight));
  ImGui::PushStyleVar(ImGuiStyleVar_WindowPadding, ImVec2(8, 5));
  ImGui::Begin(
      "status", nullptr,
      ImGuiWindowFlags_NoDecoration | ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoSavedSettings | kPanelFlags);
  if (app.status.error) {
    ImGui::TextColored(kErrorText, "error: %s", app.status.text.c_str());
  } else {
    ImGui::TextUnformatted(app.status.text.c_str());
  }
  const int face = app.ui.hover_face;
  if (face >= 0 && app.session.has_mesh() && face < app.session.mesh().num_faces()) {
    const Mesh& m = app.session.mesh();
    const int label = m.has_labels() ? m.face_label(face) : -1;
    std::string text = "face " + std::to_string(face);
    if (label >= 0) text += "  " + m.label_names()[static_cast<std::size_t>(label)];
    ImGui::SameLine(std::max(ImGui::GetCursorPosX() + 20.0f, io.DisplaySize.x - 260.0f));
    ImGui::TextDisabled("%s", text.c_str());
  }
  ImGui::End();
  ImGui::PopStyleVar();
}

void help_window(App& app) {
  if (!app.ui.show_help) return;
  ImGuiIO& io = ImGui::GetIO();
  ImGui::SetNextWindowPos(ImVec2(io.DisplaySize.x * 0.5f, io.DisplaySize.y * 0.4f), ImGuiCond_Always,
                          ImVec2(0.5f, 0.5f));
  ImGui::Begin("Shortcuts", &app.ui.show_help, ImGuiWindowFlags_AlwaysAutoResize | ImGuiWindowFlags_NoSavedSettings);
  const char* rows[][2] = {{"left drag on mesh", "paint"},
                           {"shift / right drag", "erase"},
                           {"E", "toggle erase mode"},
                           {"[  ]  or ctrl+wheel", "brush radius"},
                           {"left drag off mesh", "orbit"},
                           {"middle / alt drag", "pan"},
                           {"wheel", "zoom"},
                           {"F", "frame the mesh"},
                           {"Ctrl+Z", "undo"},
                           {"Ctrl+Shift+Z, Ctrl+Y", "redo"},
                           {"Esc", "cancel the swap preview"},
                           {"F1 or ?", "this help"},
                           {"Ctrl+Q", "quit"}};
  for (const auto& r : rows) {
    ImGui::TextUnformatted(r[0]);
    ImGui::SameLine(170.0f);
    ImGui::TextDisabled("%s", r[1]);
  }
  ImGui::End();
}

}  // namespace graft::gui
