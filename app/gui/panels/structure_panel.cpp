// The structural mode in the window: the Reeb graph drawn over the open mesh (each node at its
// patch's centroid, each arc a line, the nodes the painted region stands for highlighted) and
// over the picked result's mesh (the nodes matched to the painted ones highlighted), and
// "Label from this mesh", which carries the picked mesh's labels onto the open one through the
// structural matching (core/structure).
#include <imgui.h>

#include <cmath>
#include <glm/glm.hpp>
#include <memory>
#include <vector>

#include "app/gui/app.hpp"
#include "app/gui/layout.hpp"
#include "app/gui/panels/panels.hpp"
#include "app/scene/render_mesh.hpp"
#include "core/structure/match.hpp"

namespace graft::gui {
namespace {

constexpr ImU32 kGraphArc = IM_COL32(25, 30, 40, 235);
constexpr ImU32 kGraphNode = IM_COL32(250, 250, 250, 255);
constexpr ImU32 kGraphOutline = IM_COL32(25, 30, 40, 255);
// The painted region's nodes, and their matches on the picked mesh: one color for both sides of
// the correspondence (the retrieved magenta would vanish into the retrieved region's overlay).
constexpr ImU32 kGraphLit = IM_COL32(255, 225, 0, 255);

// A graph's node positions in the drawn mesh's frame (the up axis turned as the mesh is), kept
// while the graph and the up axis stay (node_centroids reads every face).
struct StructureDrawCache {
  std::shared_ptr<const structure::ReebGraph> graph;
  int up = -1;
  std::vector<glm::vec3> points;
};

const std::vector<glm::vec3>& structure_points(StructureDrawCache& cache, const Mesh& mesh,
                                               const std::shared_ptr<const structure::ReebGraph>& graph, int up) {
  if (cache.graph == graph && cache.up == up) return cache.points;
  cache.points.clear();
  for (const Vec3& c : structure::node_centroids(mesh, *graph))
    cache.points.emplace_back(float(c.x()), float(c.y()), float(c.z()));
  scene::rotate_up_axis(cache.points, kUpAxes[up]);
  cache.graph = graph;
  cache.up = up;
  return cache.points;
}

// Draws the graph through `camera` into `rect` of the screen; `mark` per node: 0 plain, else lit
// (painted, or matched to a painted one). Over the mesh, not hidden by it: a node's centroid lies inside its
// limb, so a depth test would hide nearly all of them.
void draw_structure(ImDrawList* draw, const Rect& rect, const render::OrbitCamera& camera,
                    const structure::ReebGraph& graph, const std::vector<glm::vec3>& points,
                    const std::vector<char>& mark) {
  const glm::mat4 vp = camera.projection_matrix(rect.w / rect.h) * camera.view_matrix();
  std::vector<ImVec2> screen(points.size());
  std::vector<char> front(points.size(), 0);
  for (std::size_t k = 0; k < points.size(); ++k) {
    const glm::vec4 c = vp * glm::vec4(points[k], 1.0f);
    if (c.w <= 1e-6f) continue;  // behind the eye
    front[k] = 1;
    screen[k] = ImVec2(rect.x + (c.x / c.w * 0.5f + 0.5f) * rect.w, rect.y + (0.5f - c.y / c.w * 0.5f) * rect.h);
  }
  draw->PushClipRect(ImVec2(rect.x, rect.y), ImVec2(rect.x + rect.w, rect.y + rect.h), true);
  for (const auto& a : graph.arcs) {
    if (front[static_cast<std::size_t>(a.from)] && front[static_cast<std::size_t>(a.to)])
      draw->AddLine(screen[static_cast<std::size_t>(a.from)], screen[static_cast<std::size_t>(a.to)], kGraphArc, 2.5f);
  }
  for (std::size_t k = 0; k < points.size(); ++k) {
    if (!front[k]) continue;
    // Bigger for a bigger patch: the body stands out from the slivers around it.
    const float r = 4.0f + 9.0f * std::sqrt(static_cast<float>(graph.nodes[k].area));
    const ImU32 fill = mark[k] ? kGraphLit : kGraphNode;
    const float grow = mark[k] ? 3.0f : 0.0f;
    draw->AddCircleFilled(screen[k], r + grow, fill, 20);
    draw->AddCircle(screen[k], r + grow, kGraphOutline, 20, 1.5f);
  }
  draw->PopClipRect();
}

}  // namespace

// Shown in the structural mode (and while the graph is drawn, so that it can be turned off).
void structure_panel(App& app) {
  Session& session = app.session;
  if (!session.structural && !app.ui.show_graph) return;
  ImGui::Checkbox("Reeb graph", &app.ui.show_graph);
  if (ImGui::IsItemHovered())
    ImGui::SetTooltip(
        "draw the structural mode's graph over the meshes: the painted region's nodes "
        "and their matches on the picked mesh in yellow");
  if (app.ui.show_graph && session.has_mesh() && !session.mesh_graph()) {
    ImGui::SameLine();
    ImGui::TextDisabled(session.mesh_graph_error().empty() ? "building..." : "failed (see the status bar)");
  }
  // The picked result's labels onto the open mesh (labeled or not), by matching their graphs.
  const auto& results = session.results();
  const bool can = results && session.picked() >= 0 && !session.label_from_running();
  if (!can) ImGui::BeginDisabled();
  if (ImGui::Button("Label from this mesh")) app.start_label_from();
  if (!can) ImGui::EndDisabled();
  if (ImGui::IsItemHovered(ImGuiHoveredFlags_AllowWhenDisabled))
    ImGui::SetTooltip("give the open mesh the picked result's labels, carried over matched Reeb-graph nodes");
}

void structure_overlay(App& app) {
  Session& session = app.session;
  if (!app.ui.show_graph || !session.has_mesh()) return;
  static StructureDrawCache source_cache, target_cache;
  const auto graph = session.mesh_graph();
  if (!graph) return;
  ImDrawList* draw = ImGui::GetBackgroundDrawList();
  const int up = app.settings.up_axis;
  try {
    const auto& points = structure_points(source_cache, session.mesh(), graph, up);
    std::vector<char> mark(graph->nodes.size(), 0);
    for (int n : structure::painted_nodes(session.mesh(), *graph, session.live_selection()))
      mark[static_cast<std::size_t>(n)] = 1;
    draw_structure(draw, app.scene->source_rect(), app.scene->camera(), *graph, points, mark);
    // The picked structural answer's mesh, with the nodes matched to the painted ones.
    const auto& results = session.results();
    const render::OrbitCamera* camera = app.scene->target_camera();
    if (!camera || !results || !results->structural || session.picked() < 0 || session.swap_preview()) return;
    const auto& hit = results->hits[static_cast<std::size_t>(session.picked())];
    const auto target = session.entry_graph(hit.entry);
    const auto* db = session.database().database();
    if (!target || !db) return;
    const Mesh& target_mesh = *db->entries().at(static_cast<std::size_t>(hit.entry)).mesh;
    const auto& target_points = structure_points(target_cache, target_mesh, target, up);
    std::vector<char> target_mark(target->nodes.size(), 0);
    for (const auto& pair : hit.nodes) target_mark[static_cast<std::size_t>(pair.second)] = 1;
    draw_structure(draw, app.scene->target_rect(), *camera, *target, target_points, target_mark);
  } catch (const std::exception& e) {
    app.ui.show_graph = false;  // said once, not every frame
    app.set_status(std::string("Reeb graph: ") + e.what(), true);
  }
}

void App::start_label_from() {
  try {
    session.start_label_from();
    set_status("carrying labels over by structure...", false);
  } catch (const std::exception& e) {
    set_status(std::string("label from this mesh: ") + e.what(), true);
  }
}

void App::report_label_from() {
  if (!session.label_from_error().empty()) {
    set_status("label from this mesh: " + session.label_from_error(), true);
  } else if (!session.label_from_report().empty()) {
    set_status(session.label_from_report(), false);
  }
}

}  // namespace graft::gui
