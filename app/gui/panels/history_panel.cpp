#include <imgui.h>

#include "app/gui/app.hpp"
#include "app/gui/panels/panels.hpp"

namespace graft::gui {

// Every entry, the current one selected, those after it (redo) greyed; a click goes back to one.
void history_panel(App& app) {
  Session& session = app.session;
  ImGui::TextUnformatted("History");
  ImGui::SameLine();
  if (ImGui::SmallButton("Undo")) app.undo();
  ImGui::SameLine();
  if (ImGui::SmallButton("Redo")) app.redo();
  ImGui::BeginChild("history", ImVec2(0, 0), true);
  const auto& entries = session.history().entries();
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const bool current = int(i) == session.history().position();
    const bool future = int(i) > session.history().position();
    if (future) ImGui::PushStyleColor(ImGuiCol_Text, ImVec4(0.55f, 0.55f, 0.55f, 1.0f));
    const std::string text = app.history_row(i) + "##h" + std::to_string(i);
    if (ImGui::Selectable(text.c_str(), current)) session.goto_history(int(i));
    if (future) ImGui::PopStyleColor();
  }
  ImGui::EndChild();
}

}  // namespace graft::gui
