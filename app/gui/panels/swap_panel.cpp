#include <imgui.h>

#include "app/gui/app.hpp"
#include "app/gui/panels/panels.hpp"

namespace graft::gui {

void swap_panel(App& app) {
  Session& session = app.session;
  Settings& s = app.settings;
  ImGui::TextUnformatted("Swap");
  float e = float(s.elasticity), o = float(s.overlap);
  ImGui::SetNextItemWidth(150.0f);
  if (ImGui::SliderFloat("Elasticity", &e, 0.0f, 1.0f)) s.elasticity = e;
  ImGui::SetNextItemWidth(150.0f);
  ImGui::SliderInt("Iterations", &s.iterations, 0, 50);
  ImGui::SetNextItemWidth(150.0f);
  if (ImGui::SliderFloat("Overlap", &o, 0.0f, 1.0f)) s.overlap = o;
  if (session.swap_running()) {
    ImGui::TextDisabled("swapping %c", "|/-\\"[int(ImGui::GetTime() * 8.0) % 4]);
  } else if (ImGui::Button("Swap")) {
    app.start_swap();
  }
  if (!session.swap_preview()) return;
  ImGui::SameLine();
  if (ImGui::Button("Accept")) {
    session.accept_swap();
    app.set_status("swap accepted", false);
  }
  ImGui::SameLine();
  if (ImGui::Button("Cancel")) session.cancel_swap();
}

}  // namespace graft::gui
