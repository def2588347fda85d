#include <imgui.h>

#include "app/gui/app.hpp"
#include "app/gui/panels/panels.hpp"

namespace graft::gui {

void brush_panel(App& app) {
  Session& session = app.session;
  ImGui::TextUnformatted("Brush");
  float radius = float(session.brush_radius);
  ImGui::SetNextItemWidth(160.0f);
  if (ImGui::SliderFloat("Radius", &radius, 0.001f, 0.5f, "%.3f", ImGuiSliderFlags_Logarithmic)) {
    session.brush_radius = radius;
  }
  ImGui::Checkbox("Erase mode (E)", &app.ui.erase_mode);
  ImGui::SameLine();
  if (ImGui::Button("Clear")) session.clear_selection();
  if (!session.has_mesh()) return;
  ImGui::Text("%d selected vertices", int(session.live_selection().size()));
  if (ImGui::Button("Query now")) app.query_now();
  if (session.query_running()) {
    ImGui::SameLine();
    ImGui::TextDisabled("querying...");
  }
}

}  // namespace graft::gui
