#include <imgui.h>

#include <algorithm>
#include <cstdio>

#include "app/gui/app.hpp"
#include "app/gui/layout.hpp"
#include "app/gui/panels/panel_util.hpp"
#include "app/gui/panels/panels.hpp"

namespace graft::gui {
namespace {

constexpr const char* kPickerTitle = "Choose a database folder";

// A small folder browser: the sub-folders of ui.picker_dir, up, and "Use this folder".
void folder_picker(App& app) {
  ImGui::SetNextWindowSize(ImVec2(460, 380), ImGuiCond_Appearing);
  if (!ImGui::BeginPopupModal(kPickerTitle, nullptr, ImGuiWindowFlags_NoSavedSettings)) return;
  fs::path& dir = app.ui.picker_dir;
  ImGui::TextWrapped("%s", dir.string().c_str());
  if (ImGui::Button("Up") && dir.has_parent_path()) dir = dir.parent_path();
  ImGui::SameLine();
  if (ImGui::Button("Use this folder")) {
    app.ui.database_text = dir.string();
    app.rescan();
    ImGui::CloseCurrentPopup();
  }
  ImGui::SameLine();
  if (ImGui::Button("Cancel")) ImGui::CloseCurrentPopup();
  ImGui::BeginChild("folders", ImVec2(0, 0), true);
  std::vector<fs::path> folders;
  std::error_code ec;
  for (fs::directory_iterator it(dir, fs::directory_options::skip_permission_denied, ec), end; !ec && it != end;
       it.increment(ec)) {
    std::error_code e2;
    if (it->is_directory(e2) && it->path().filename().string().rfind('.', 0) != 0) folders.push_back(it->path());
  }
  std::sort(folders.begin(), folders.end());
  fs::path next;
  for (const fs::path& f : folders) {
    if (ImGui::Selectable((f.filename().string() + "/").c_str(), false, ImGuiSelectableFlags_AllowDoubleClick)) {
      next = f;
    }
  }
  if (folders.empty()) ImGui::TextDisabled(ec ? "cannot list this folder" : "no sub-folders");
  ImGui::EndChild();
  if (!next.empty()) dir = next;
  ImGui::EndPopup();
}

// The scanned meshes, each with its thumbnail once the background index has loaded it. Only the
// visible rows are laid out (ImGuiListClipper): a database of thousands of meshes scrolls at the
// frame rate of a short one.
void mesh_list(App& app) {
  const auto snap = app.session.database().snapshot();
  const float list_height = std::max(100.0f, ImGui::GetContentRegionAvail().y - 380.0f);
  ImGui::BeginChild("meshes", ImVec2(0, list_height), true);
  ImGuiListClipper clipper;
  clipper.Begin(static_cast<int>(app.scan.entries.size()));
  while (clipper.Step()) {
    for (int row = clipper.DisplayStart; row < clipper.DisplayEnd; ++row) {
      const auto i = static_cast<std::size_t>(row);
      const DatabaseEntry& e = app.scan.entries[i];
      const fs::path absolute = fs::absolute(e.path);
      const bool current =
          app.session.has_mesh() && !app.session.mesh_path().empty() && absolute == app.session.mesh_path();
      // The index knows labels inside the mesh file too (PLY); the quick scan only label files.
      const auto* indexed = snap ? snap->find(absolute) : nullptr;
      const bool labeled = indexed ? indexed->labeled() : e.labeled;
      std::string label = e.display_name + (labeled ? "" : "  (unlabeled)") + "##" + std::to_string(i);
      const ImVec2 start = ImGui::GetCursorPos();
      if (ImGui::Selectable(label.c_str(), current, 0, ImVec2(0, kThumbRow))) app.open(e.path);
      const ImVec2 end = ImGui::GetCursorPos();
      // The thumbnail to the right of the name, once the index has the mesh.
      if (indexed && indexed->mesh && ImGui::IsItemVisible()) {
        if (const GLuint tex = app.thumbnail("m:" + e.path.string(), indexed->mesh, nullptr)) {
          ImGui::SetCursorPos(ImVec2(ImGui::GetWindowContentRegionMax().x - kThumbRow, start.y));
          thumb_image(tex, kThumbRow);
          ImGui::SetCursorPos(end);
        }
      }
    }
  }
  clipper.End();
  if (app.scan.entries.empty()) ImGui::TextDisabled("no meshes (.off .obj .ply .stl)");
  ImGui::EndChild();
}

}  // namespace

void database_panel(App& app) {
  ImGui::TextUnformatted("Database");
  char buffer[1024];
  std::snprintf(buffer, sizeof buffer, "%s", app.ui.database_text.c_str());
  ImGui::SetNextItemWidth(-70.0f);
  if (ImGui::InputText("##db", buffer, sizeof buffer, ImGuiInputTextFlags_EnterReturnsTrue)) {
    app.ui.database_text = buffer;
    app.rescan();
  } else {
    app.ui.database_text = buffer;
  }
  ImGui::SameLine();
  if (ImGui::Button("Rescan")) app.rescan();
  if (ImGui::SmallButton("Browse...")) {
    std::error_code ec;
    app.ui.picker_dir = fs::is_directory(app.ui.database_text, ec)
                            ? fs::absolute(app.ui.database_text).lexically_normal()
                            : fs::current_path(ec);
    ImGui::OpenPopup(kPickerTitle);
  }
  ImGui::SameLine();
  ImGui::TextDisabled("or drop a folder on the window");
  folder_picker(app);
  if (!app.scan.skipped.empty()) {
    ImGui::TextColored(kErrorText, "%zu skipped (hover for why)", app.scan.skipped.size());
    if (ImGui::IsItemHovered()) {
      ImGui::BeginTooltip();
      for (const std::string& why : app.scan.skipped) ImGui::TextUnformatted(why.c_str());
      ImGui::EndTooltip();
    }
  }
  const auto& db = app.session.database();
  if (db.running()) {
    // While indexing, the window answers over the meshes ready so far (the results say so).
    const std::string stage = db.stage();
    ImGui::ProgressBar(db.progress(), ImVec2(-1, 0), stage.empty() ? "indexing..." : stage.c_str());
  } else if (!db.error().empty()) {
    ImGui::TextColored(kErrorText, "index failed");
  } else if (db.ready()) {
    ImGui::TextDisabled("indexed: %d labeled meshes, %zu labels", db.database()->num_labeled(),
                        db.database()->label_space().size());
  }
  mesh_list(app);
}

}  // namespace graft::gui
