#include <imgui.h>

#include <algorithm>
#include <cmath>

#include "app/gui/app.hpp"
#include "app/gui/layout.hpp"
#include "app/gui/panels/panel_util.hpp"
#include "app/gui/panels/panels.hpp"

namespace graft::gui {

void results_panel(App& app) {
  Session& session = app.session;
  ImGui::TextUnformatted("Retrieved regions");
  // Each region is sized like the painted share of its mesh, times this factor: precise keeps
  // the most similar core, loose takes in more around it. Requeries when released.
  float scale = float(session.answer.scale);
  ImGui::SetNextItemWidth(150.0f);
  ImGui::SliderFloat("precise - loose", &scale, float(kMinAnswerScale), float(kMaxAnswerScale), "%.2fx",
                     ImGuiSliderFlags_Logarithmic);
  session.answer.scale = scale;
  if (ImGui::IsItemDeactivatedAfterEdit()) app.query_now();
  // By the parts' structure (Reeb graphs) instead of their labels: for databases nobody labeled.
  if (ImGui::Checkbox("by structure", &session.structural)) app.query_now();
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip("match the painted region's Reeb-graph nodes on every mesh (no labels needed)");
  const auto& results = session.results();
  ImGui::BeginChild("results", ImVec2(0, ImGui::GetContentRegionAvail().y * 0.45f), true);
  if (!results) {
    ImGui::TextDisabled("paint on the mesh to query");
    ImGui::EndChild();
    return;
  }
  if (!results->error.empty()) ImGui::TextColored(kErrorText, "%s", results->error.c_str());
  if (const std::string over = App::answers_over(*results); !over.empty()) ImGui::TextDisabled("%s", over.c_str());
  const auto* db = session.database().database();
  for (std::size_t i = 0; i < results->hits.size(); ++i) {
    const auto& h = results->hits[i];
    const std::string text = App::result_row(i, h) + "##r" + std::to_string(i);
    const ImVec2 start = ImGui::GetCursorPos();
    if (ImGui::Selectable(text.c_str(), session.picked() == int(i), 0, ImVec2(0, kThumbRow))) {
      session.pick_result(int(i));
    }
    const ImVec2 end = ImGui::GetCursorPos();
    // The retrieved region in magenta on its mesh, to the right.
    // Entry numbers stay valid in later snapshots of the folder (Session::database).
    if (ImGui::IsItemVisible() && db && h.entry >= 0 && h.entry < static_cast<int>(db->entries().size())) {
      const auto& entry = db->entries()[static_cast<std::size_t>(h.entry)];
      if (const GLuint tex = app.thumbnail("r:" + std::to_string(app.ui.results_generation) + ":" + std::to_string(i),
                                           entry.mesh, &h.vertices)) {
        ImGui::SetCursorPos(ImVec2(ImGui::GetWindowContentRegionMax().x - kThumbRow, start.y));
        thumb_image(tex, kThumbRow);
        ImGui::SetCursorPos(end);
      }
    }
  }
  if (results->hits.empty() && results->error.empty()) ImGui::TextDisabled("nothing matches");
  ImGui::EndChild();
}

// One row per label the fitted ellipsoid constrains: the bar spans the label's normalized
// distances on the source (0 at the left), the band is center +- axis (what q < 1 accepts along
// that label alone), the tick is the center. Unconstrained labels are listed as such.
void ellipsoid_panel(App& app) {
  const Session& session = app.session;
  const auto& results = session.results();
  if (!results || !results->error.empty() || !session.database().ready()) return;
  if (!ImGui::CollapsingHeader("Ellipsoid axes")) return;
  const select::Ellipsoid& e = results->ellipsoid;
  const auto& space = session.database().database()->label_space();
  const int dims = std::min(e.dims(), static_cast<int>(space.size()));
  double top = 0.0;
  for (int d = 0; d < dims; ++d) {
    if (std::isfinite(e.axes[d])) top = std::max(top, e.center[d] + e.axes[d]);
  }
  if (top <= 0.0) top = 1.0;
  ImDrawList* draw = ImGui::GetWindowDrawList();
  const float name_w = 80.0f, bar_h = 10.0f;
  for (int d = 0; d < dims; ++d) {
    const std::string& name = space[static_cast<std::size_t>(d)];
    ImGui::TextUnformatted(name.c_str());
    ImGui::SameLine(name_w);
    if (!std::isfinite(e.axes[d])) {
      ImGui::TextDisabled("unconstrained");
      continue;
    }
    const ImVec2 p = ImGui::GetCursorScreenPos();
    const float w = std::max(40.0f, ImGui::GetContentRegionAvail().x - 4.0f);
    auto x_of = [&](double v) { return p.x + static_cast<float>(std::clamp(v / top, 0.0, 1.0)) * w; };
    const float lo = x_of(e.center[d] - e.axes[d]), hi = std::max(x_of(e.center[d] + e.axes[d]), lo + 1.0f);
    draw->AddRectFilled(ImVec2(p.x, p.y + 3), ImVec2(p.x + w, p.y + 3 + bar_h), IM_COL32(215, 215, 220, 255));
    draw->AddRectFilled(ImVec2(lo, p.y + 3), ImVec2(hi, p.y + 3 + bar_h), IM_COL32(240, 0, 210, 200));
    draw->AddLine(ImVec2(x_of(e.center[d]), p.y + 1), ImVec2(x_of(e.center[d]), p.y + 5 + bar_h),
                  IM_COL32(30, 30, 30, 255), 2.0f);
    ImGui::Dummy(ImVec2(w, bar_h + 6));
    if (ImGui::IsItemHovered()) ImGui::SetTooltip("%s: center %.3f, axis %.3f", name.c_str(), e.center[d], e.axes[d]);
  }
  ImGui::TextDisabled("%d COBYLA evaluations", e.evaluations);
}

}  // namespace graft::gui
