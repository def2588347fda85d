#include <imgui.h>

#include <algorithm>

#include "app/gui/app.hpp"
#include "app/gui/panels/panel_util.hpp"
#include "app/gui/panels/panels.hpp"

namespace graft::gui {
namespace {

// Learned labels for an unlabeled mesh (or new ones for a labeled one), and the brush
// correction: paint faces, choose a label in the list, "Relabel painted".
void labeling(App& app, const Mesh& mesh) {
  Session& session = app.session;
  ImGui::SetNextItemWidth(180.0f);
  ImGui::InputTextWithHint("##model", "model (empty: learn)", app.ui.label_model, sizeof app.ui.label_model);
  if (ImGui::IsItemHovered()) {
    ImGui::SetTooltip(
        "a model from `graft label train`; empty: learn from the labeled meshes of this mesh's "
        "database folder");
  }
  ImGui::SameLine();
  if (session.labeling_running()) {
    ImGui::ProgressBar(session.labeling_progress(), ImVec2(-1, 0), session.labeling_stage().c_str());
  } else if (ImGui::Button(mesh.has_labels() ? "Relabel" : "Label")) {
    app.start_labeling(app.ui.label_model);
  }
  if (!mesh.has_labels()) return;
  // By name only: Mesh::labels() would copy every face's label each frame.
  std::string& choice = app.ui.relabel_choice;
  const auto& names = mesh.label_names();
  const bool known =
      std::any_of(names.begin(), names.end(), [&](const std::string& n) { return label_key(n) == label_key(choice); });
  if (!known) choice = names.front();
  const bool can = !session.live_selection().empty();
  if (!can) ImGui::BeginDisabled();
  if (ImGui::Button(("Relabel painted as " + choice).c_str())) app.relabel(choice);
  if (!can) ImGui::EndDisabled();
}

// Each label in its color; a click chooses the label that "Relabel painted" gives.
void label_list(App& app, const Mesh& mesh) {
  ImGui::BeginChild("labels", ImVec2(0, 0), false);
  const auto& names = mesh.label_names();
  for (std::size_t k = 0; k < names.size(); ++k) {
    ImGui::ColorButton(("##c" + std::to_string(k)).c_str(), imgui_color(render::label_color(names[k])),
                       ImGuiColorEditFlags_NoTooltip, ImVec2(14, 14));
    ImGui::SameLine();
    if (ImGui::Selectable(names[k].c_str(), app.ui.relabel_choice == names[k])) app.ui.relabel_choice = names[k];
  }
  ImGui::EndChild();
}

}  // namespace

void labels_panel(App& app) {
  const Session& session = app.session;
  if (!session.has_mesh()) {
    ImGui::TextDisabled("click a mesh to show it");
    return;
  }
  const Mesh& mesh = session.mesh();
  const std::string edited = "(edited: " + session.history().current().action + ", not saved)";
  ImGui::Text("%s", session.mesh_path().empty() ? edited.c_str() : session.mesh_path().filename().string().c_str());
  ImGui::Text("%d vertices, %d faces", mesh.num_vertices(), mesh.num_faces());
  ImGui::SetNextItemWidth(180.0f);
  ImGui::InputText("##export", app.ui.export_path, sizeof app.ui.export_path);
  ImGui::SameLine();
  if (ImGui::Button("Export")) app.export_mesh();
  labeling(app, mesh);
  if (mesh.has_labels()) label_list(app, mesh);
}

}  // namespace graft::gui
