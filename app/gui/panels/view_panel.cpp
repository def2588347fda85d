#include <imgui.h>

#include "app/gui/app.hpp"
#include "app/gui/panels/panels.hpp"

namespace graft::gui {

void view_panel(App& app) {
  Scene& scene = *app.scene;
  if (ImGui::Button("Front")) scene.reset_camera(render::View::front);
  ImGui::SameLine();
  if (ImGui::Button("Side")) scene.reset_camera(render::View::side);
  ImGui::SameLine();
  if (ImGui::Button("Top")) scene.reset_camera(render::View::top);
  ImGui::SameLine();
  if (ImGui::Button("Iso")) scene.reset_camera(render::View::iso);
  ImGui::Checkbox("Flat", &app.settings.flat);
  ImGui::SameLine();
  ImGui::Checkbox("Wire", &app.settings.wireframe);
  ImGui::SameLine();
  ImGui::Checkbox("Labels", &app.settings.labels);
  ImGui::SetNextItemWidth(60.0f);
  const char* up_names[] = {"y", "z", "x"};  // kUpAxes
  ImGui::Combo("Up axis", &app.settings.up_axis, up_names, 3);
  const auto& db = app.session.database();
  if (!db.ready()) return;
  // A heat map of one dimension of the open mesh's descriptor (a label's distance).
  int& dim = app.ui.heat_dim;
  const auto& space = db.database()->label_space();
  const std::string preview = dim < 0 || dim >= int(space.size()) ? "off" : space[std::size_t(dim)];
  ImGui::SetNextItemWidth(150.0f);
  if (ImGui::BeginCombo("Descriptor", preview.c_str())) {
    if (ImGui::Selectable("off", dim < 0)) dim = -1;
    for (int d = 0; d < int(space.size()); ++d) {
      if (ImGui::Selectable(space[std::size_t(d)].c_str(), dim == d)) dim = d;
    }
    ImGui::EndCombo();
  }
}

}  // namespace graft::gui
