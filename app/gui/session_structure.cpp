// The structural mode's part of the session: the open mesh's Reeb graph (drawn over it by
// panels/structure_panel.cpp), the database meshes' graphs, and labels carried from a labeled
// mesh through the structural matching ("Label from this mesh").
#include <algorithm>

#include "app/gui/session.hpp"
#include "core/structure/match.hpp"
#include "core/util/error.hpp"

namespace graft::gui {

std::shared_ptr<const structure::ReebGraph> Session::mesh_graph() {
  if (!has_mesh()) return nullptr;
  take_mesh_graph(mesh_graph_job_.poll());
  const auto mesh = mesh_ptr();
  if (mesh_graph_.mesh == mesh) return mesh_graph_.graph;
  // Another state's graph is on its way: this one starts when it has arrived.
  if (mesh_graph_job_.running()) return nullptr;
  const structure::ReebOptions options = graphs_->options();
  const structure::GraphCacheUse disk = graphs_->disk();
  mesh_graph_job_.start(history_.key(), [mesh, options, disk] {
    GraphOutcome out;
    out.mesh = mesh;
    try {
      out.graph = std::make_shared<const structure::ReebGraph>(structure::cached_reeb_graph(*mesh, options, disk));
    } catch (const std::exception& e) {
      out.error = e.what();
    }
    return out;
  });
  return nullptr;
}

void Session::wait_mesh_graph() {
  // At most two builds: the one running for an older state, then the current one.
  for (int k = 0; k < 3 && has_mesh(); ++k) {
    mesh_graph();
    if (mesh_graph_.mesh == mesh_ptr()) return;
    take_mesh_graph(mesh_graph_job_.wait());
  }
}

bool Session::take_mesh_graph(std::optional<GraphOutcome> out) {
  if (!out) return false;
  mesh_graph_ = std::move(*out);
  mesh_graph_error_ = mesh_graph_.error;
  changed();
  return true;
}

std::shared_ptr<const structure::ReebGraph> Session::entry_graph(int entry) {
  const semantic::Database* db = db_.database();
  if (!db || entry < 0 || entry >= static_cast<int>(db->entries().size())) return nullptr;
  const auto& e = db->entries()[static_cast<std::size_t>(entry)];
  if (!e.mesh) return nullptr;
  return graphs_->get(e.path.string(), *e.mesh);
}

void Session::start_label_from() {
  if (label_from_job_.running()) throw InputError("labels from a mesh are already on their way");
  if (!has_mesh()) throw InputError("no mesh is open");
  const semantic::Database* db = db_.database();
  if (!db || !results_ || picked_ < 0) throw InputError("pick a retrieved region first: its mesh gives the labels");
  const auto& hit = results_->hits[static_cast<std::size_t>(picked_)];
  if (hit.entry < 0 || hit.entry >= static_cast<int>(db->entries().size()))
    throw InputError("the picked region's mesh is not in the index");
  const auto& e = db->entries()[static_cast<std::size_t>(hit.entry)];
  const std::string name = e.path.filename().string();
  if (!e.mesh) throw InputError(name + " is not loaded");
  if (!e.mesh->has_labels()) throw InputError(name + " has no labels to give");
  auto mesh = mesh_ptr();
  std::shared_ptr<const Mesh> target = e.mesh;
  // The open mesh's graph when it is already built (the drawn one); else the worker builds it.
  std::shared_ptr<const structure::ReebGraph> source = mesh_graph_.mesh == mesh ? mesh_graph_.graph : nullptr;
  label_from_error_.clear();
  label_from_job_.start(history_.key(), [mesh, target, source, name, key = e.path.string(), graphs = graphs_] {
    LabelFromOutcome out;
    try {
      auto src = source ? source
                        : std::make_shared<const structure::ReebGraph>(
                              structure::cached_reeb_graph(*mesh, graphs->options(), graphs->disk()));
      const auto tgt = graphs->get(key, *target);
      const structure::Matching m = structure::match_graphs(*src, *tgt, {}, structure::node_placement(*mesh, *src),
                                                            structure::node_placement(*target, *tgt));
      out.labels = structure::transfer_labels(*src, *mesh, *tgt, *target, m, structure::RefineOptions{});
      const auto matched =
          std::count_if(m.source_to_target.begin(), m.source_to_target.end(), [](int t) { return t >= 0; });
      out.report = "labeled " + std::to_string(mesh->num_faces()) + " faces from " + name + " by structure (" +
                   std::to_string(matched) + " of " + std::to_string(src->nodes.size()) + " nodes matched)";
    } catch (const std::exception& e) {
      out.error = e.what();
    }
    return out;
  });
}

bool Session::poll_label_from() { return take_label_from(label_from_job_.poll()); }

void Session::wait_label_from() { take_label_from(label_from_job_.wait()); }

bool Session::take_label_from(std::optional<LabelFromOutcome> out) {
  if (!out) return false;
  label_from_report_.clear();
  if (label_from_job_.stale(history_.key())) {
    label_from_error_ = "the mesh changed while its labels were carried over; label from the mesh again";
    return true;
  }
  label_from_error_ = out->error;
  if (out->labels) {
    auto labeled = std::make_shared<Mesh>(mesh());
    labeled->set_labels(*out->labels);
    label_from_report_ = out->report;
    // In memory only, as the learned labels (a session save writes it beside the session file).
    push("label", std::move(labeled), {}, {});
  }
  return true;
}

}  // namespace graft::gui
