#include <imgui.h>

#include <array>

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
  ImGui::SliderInt("Iterations", &s.iterations, 0, kMaxSwapIterations);
  ImGui::SetNextItemWidth(150.0f);
  if (ImGui::SliderFloat("Overlap", &o, 0.0f, 1.0f)) s.overlap = o;
  if (session.swap_running()) {
    ImGui::TextDisabled("swapping %c", "|/-\\"[int(ImGui::GetTime() * 8.0) % 4]);
  } else if (ImGui::Button("Swap")) {
    // A new swap starts straight: the twist, tilt and scale belong to the preview they corrected.
    app.ui.twist_deg = app.ui.tilt_deg = 0.0;
    app.ui.part_scale = 1.0;
    app.ui.adjust_undo.clear();
    app.ui.adjust_edit = {0.0, 0.0, 1.0};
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
  if (!session.swap_preview()) return;
  // The new part's correction around its rim: the sliders move freely, the swap runs again when
  // one is let go (each change undoable).
  std::array<double, 3>& v = app.ui.adjust_edit;
  float twist = float(v[0]), tilt = float(v[1]), scale = float(v[2]);
  bool changed = false;
  ImGui::SetNextItemWidth(150.0f);
  if (ImGui::SliderFloat("Twist", &twist, -180.0f, 180.0f, "%.0f deg")) v[0] = twist;
  changed = changed || ImGui::IsItemDeactivatedAfterEdit();
  ImGui::SetNextItemWidth(150.0f);
  if (ImGui::SliderFloat("Tilt", &tilt, -90.0f, 90.0f, "%.0f deg")) v[1] = tilt;
  changed = changed || ImGui::IsItemDeactivatedAfterEdit();
  ImGui::SetNextItemWidth(150.0f);
  if (ImGui::SliderFloat("Part scale", &scale, 0.5f, 2.0f, "%.2f")) v[2] = scale;
  changed = changed || ImGui::IsItemDeactivatedAfterEdit();
  if (changed && !session.swap_running()) app.adjust_swap(v[0], v[1], v[2], false);
  if (!app.ui.adjust_undo.empty() && !session.swap_running() && ImGui::Button("Undo adjustment")) {
    app.undo_adjustment();
  }
}

}  // namespace graft::gui
