#include "app/gui/session.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "core/label/evaluate.hpp"
#include "core/mesh/io.hpp"
#include "core/mesh/topology.hpp"
#include "core/util/atomic_file.hpp"
#include "core/util/error.hpp"
#include "core/util/json_fields.hpp"
#include "core/util/read_file.hpp"

namespace graft::gui {

// ---------------------------------------------------------------- History

void History::push(Snapshot s) {
  if (position_ + 1 < static_cast<int>(entries_.size())) entries_.resize(static_cast<std::size_t>(position_) + 1);
  entries_.push_back(std::move(s));
  position_ = static_cast<int>(entries_.size()) - 1;
}

bool History::undo() {
  if (!can_undo()) return false;
  --position_;
  return true;
}

bool History::redo() {
  if (!can_redo()) return false;
  ++position_;
  return true;
}

void History::set_position(int p) {
  if (p < 0 || p >= static_cast<int>(entries_.size()))
    throw InputError("history position " + std::to_string(p) + " out of range");
  position_ = p;
}

// ---------------------------------------------------------------- Session

Session::Session() = default;
Session::~Session() = default;  // the jobs wait for their workers (BackgroundJob)

void Session::push(std::string action, std::shared_ptr<const Mesh> mesh, fs::path path, std::vector<int> selection) {
  history_.push(Snapshot{std::move(action), std::move(mesh), std::move(path), std::move(selection)});
  changed();
}

void Session::open(const fs::path& path) {
  auto mesh = std::make_shared<const Mesh>(load_mesh(path));
  history_.clear();
  stroke_.reset();
  results_.reset();
  picked_ = -1;
  swap_.reset();
  changed_answer();
  // The brush keeps its size relative to the mesh (brush_fraction of the bounding box diagonal).
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  for (const auto& vh : mesh->tri().vertices()) {
    const auto p = mesh->tri().point(vh);
    for (int k = 0; k < 3; ++k) {
      lo[k] = std::min(lo[k], double(p[k]));
      hi[k] = std::max(hi[k], double(p[k]));
    }
  }
  diagonal_ = mesh->num_vertices() > 0 ? (hi - lo).norm() : 0.0;
  if (diagonal_ > 0.0) brush_radius = brush_fraction * diagonal_;
  push("open", mesh, fs::absolute(path), {});
}

void Session::begin_stroke(bool erase) {
  if (!has_mesh()) return;
  stroke_ = select::Selection(selection());
  stroke_erase_ = erase;
  stroke_view_ = stroke_->vertices();
  changed();
}

void Session::dab(const select::SurfacePoint& p, double radius) {
  if (!stroke_ || p.face < 0 || p.face >= mesh().num_faces()) return;
  const std::vector<int> disk = select::brush_disk(mesh(), p, radius);
  if (stroke_erase_) {
    stroke_->erase(disk);
  } else {
    stroke_->add(disk);
  }
  stroke_view_ = stroke_->vertices();
  changed();
}

void Session::end_stroke() {
  if (!stroke_) return;
  std::vector<int> result = stroke_->vertices();
  stroke_.reset();
  changed();
  if (result == selection()) return;
  push(stroke_erase_ ? "erase" : "paint", mesh_ptr(), mesh_path(), std::move(result));
}

const std::vector<int>& Session::live_selection() const { return stroke_ ? stroke_view_ : selection(); }

void Session::paint(const select::SurfacePoint& p, double radius, bool erase) {
  begin_stroke(erase);
  dab(p, radius);
  end_stroke();
}

void Session::clear_selection() {
  if (!has_mesh() || selection().empty()) return;
  push("clear", mesh_ptr(), mesh_path(), {});
}

bool Session::undo() {
  stroke_.reset();
  drop_swap_preview();
  changed();
  return history_.undo();
}

bool Session::redo() {
  stroke_.reset();
  drop_swap_preview();
  changed();
  return history_.redo();
}

void Session::goto_history(int position) {
  stroke_.reset();
  drop_swap_preview();
  changed();
  history_.set_position(position);
}

Eigen::MatrixXd Session::source_descriptor(const IndexSnapshot& snap, int* entry) const {
  const select::QueryIndex& index = *snap.index;
  const semantic::Database& db = snap.db;
  if (!mesh_path().empty()) {
    if (const auto* e = snap.find(mesh_path()); e && e->labeled()) {
      const int k = static_cast<int>(e - db.entries().data());
      if (entry) *entry = k;
      return index.descriptor(k);
    }
  }
  if (entry) *entry = -1;
  if (!mesh().has_labels()) throw InputError("the mesh has no labels, so no semantic descriptor");
  // A mesh the index has not reached yet (or outside the folder): its descriptor by the method
  // of the snapshot's, so that the two compare.
  semantic::DatabaseOptions options;
  options.method = snap.method;
  const auto d = semantic::cached_descriptor(mesh(), options);
  return semantic::aligned_descriptor(*d, db.label_space(), index.normalization());
}

void Session::start_index(const fs::path& dir, semantic::DatabaseOptions options, int hold) {
  ++index_run_;
  if (results_) {
    results_.reset();
    picked_ = -1;
    drop_swap_preview();
    changed_answer();
  }
  db_.start(dir, std::move(options), hold);
}

void Session::start_query() {
  if (!has_mesh()) throw InputError("no mesh is open");
  if (selection().empty()) throw InputError("paint a selection first");
  if (!db_.index()) throw InputError("the database is not indexed yet");
  query_.wait();  // a result still on its way is dropped for the new one
  if (structural) return start_structural_query();
  // The worker holds the snapshot: a newer one may replace it in the window meanwhile.
  const std::shared_ptr<const IndexSnapshot> snap = db_.snapshot();
  int entry = -1;
  Eigen::MatrixXd descriptor = source_descriptor(*snap, &entry);
  auto mesh = mesh_ptr();
  std::vector<int> sel = selection();
  const select::AnswerOptions answer = this->answer;
  const int run = index_run_;
  query_.start(history_.key(), [mesh, sel, snap, entry, answer, run, descriptor = std::move(descriptor)] {
    const select::QueryIndex* index = snap->index.get();
    QueryOutcome out;
    out.run = run;
    out.meshes = static_cast<int>(snap->db.entries().size());
    out.total = snap->total;
    const auto t0 = std::chrono::steady_clock::now();
    try {
      out.ellipsoid = select::fit_ellipsoid(*mesh, descriptor, sel);
      const select::Painted painted = select::painted_region(*mesh, descriptor, sel, answer.placement_weight > 0.0);
      out.share = painted.share;
      const auto results = index->query(out.ellipsoid, painted, answer);
      const auto& entries = index->database().entries();
      for (const auto& r : results) {
        if (r.entry != entry && r.rejected) ++out.meshes_without;
      }
      for (const auto& h : select::rank_hits(results, *index, painted.share, entry)) {
        const auto& r =
            *std::find_if(results.begin(), results.end(), [&](const auto& x) { return x.entry == h.entry; });
        QueryOutcome::Hit hit;
        hit.entry = h.entry;
        hit.name = entries[static_cast<std::size_t>(h.entry)].path.stem().string();
        hit.region = h.region;
        hit.area = h.area;
        hit.mean_q = h.mean_q;
        hit.share = h.share;
        hit.vertices = r.regions[static_cast<std::size_t>(h.region)].vertices;
        out.hits.push_back(std::move(hit));
      }
    } catch (const std::exception& e) {
      out.error = e.what();
    }
    out.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return out;
  });
}

// The structural answer on every other database mesh, labeled or not: the painted region's
// Reeb-graph nodes matched onto each mesh's graph (graphs cached across queries), each matched
// piece a hit, ranked by its matching's cost (StructuralAnswer::cost, lowest first), then by how
// close its share of its mesh is to the painted share.
void Session::start_structural_query() {
  auto mesh = mesh_ptr();
  std::vector<int> sel = selection();
  const std::shared_ptr<const IndexSnapshot> snap = db_.snapshot();
  int entry = -1;
  if (!mesh_path().empty()) {
    if (const auto* e = snap->find(mesh_path())) entry = static_cast<int>(e - snap->db.entries().data());
  }
  const int run = index_run_;
  query_.start(history_.key(), [mesh, sel, snap, entry, run, graphs = graphs_] {
    const semantic::Database* database = &snap->db;
    QueryOutcome out;
    out.structural = true;
    out.run = run;
    out.meshes = static_cast<int>(database->entries().size());
    out.total = snap->total;
    const auto t0 = std::chrono::steady_clock::now();
    try {
      const structure::ReebGraph source = structure::cached_reeb_graph(*mesh, graphs->options(), graphs->disk());
      const std::vector<int> painted = structure::painted_nodes(*mesh, source, sel);
      const std::vector<Vec3> placement = structure::node_placement(*mesh, source);
      const std::vector<double> areas = vertex_areas(*mesh);
      double painted_area = 0.0, total = 0.0;
      for (int v : sel) painted_area += areas[static_cast<std::size_t>(v)];
      for (double a : areas) total += a;
      out.share = total > 0 ? painted_area / total : 0.0;
      const auto& entries = database->entries();
      for (std::size_t i = 0; i < entries.size(); ++i) {
        const auto& e = entries[i];
        if (!e.mesh || static_cast<int>(i) == entry) continue;
        const auto graph = graphs->get(e.path.string(), *e.mesh);
        const structure::StructuralAnswer a = structure::answer_on(source, placement, painted, *e.mesh, *graph);
        if (a.regions.empty()) ++out.meshes_without;
        double mesh_area = 0.0;
        for (double x : vertex_areas(*e.mesh)) mesh_area += x;
        for (std::size_t k = 0; k < a.regions.size(); ++k) {
          QueryOutcome::Hit hit;
          hit.entry = static_cast<int>(i);
          hit.name = e.path.stem().string();
          hit.region = static_cast<int>(k);
          hit.area = a.regions[k].area;
          hit.share = mesh_area > 0 ? hit.area / mesh_area : 0.0;
          hit.vertices = a.regions[k].vertices;
          hit.nodes = a.nodes;
          hit.cost = a.cost;
          out.hits.push_back(std::move(hit));
        }
      }
      const double share = std::max(out.share, 1e-12);
      std::stable_sort(out.hits.begin(), out.hits.end(), [share](const auto& a, const auto& b) {
        if (a.cost != b.cost) return a.cost < b.cost;
        return std::abs(std::log(std::max(a.share, 1e-12) / share)) <
               std::abs(std::log(std::max(b.share, 1e-12) / share));
      });
    } catch (const std::exception& e) {
      out.error = e.what();
    }
    out.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return out;
  });
}

// A query's results stay even when the selection changed meanwhile: they still answer the
// painted region they were asked for, and the next stroke asks again.
bool Session::poll_query() { return take_query(query_.poll()); }

void Session::wait_query() { take_query(query_.wait()); }

bool Session::take_query(std::optional<QueryOutcome> out) {
  if (!out) return false;
  if (out->run != index_run_) return false;  // asked over the folder before the last start_index
  results_ = std::move(out);
  picked_ = results_->hits.empty() ? -1 : 0;
  swap_.reset();
  changed_answer();
  return true;
}

void Session::pick_result(int n) {
  if (!results_ || n < 0 || n >= static_cast<int>(results_->hits.size())) {
    if (picked_ != -1) changed_answer();
    picked_ = -1;
    if (n >= 0) throw InputError("no result " + std::to_string(n));
    return;
  }
  if (picked_ != n) changed_answer();
  picked_ = n;
  drop_swap_preview();
}

void Session::start_swap(const SwapParams& params) {
  if (swap_job_.running()) throw InputError("a swap is already running");
  if (!results_ || picked_ < 0) throw InputError("pick a retrieved region first");
  if (params.elasticity < 0 || params.elasticity > 1) throw InputError("elasticity must be within [0, 1]");
  const std::shared_ptr<const IndexSnapshot> snap = db_.snapshot();
  if (!snap) throw InputError("the database is not indexed yet");
  const select::QueryIndex* index = snap->index.get();
  const auto& hit = results_->hits[static_cast<std::size_t>(picked_)];
  if (hit.entry < 0 || hit.entry >= static_cast<int>(snap->db.entries().size()))
    throw InputError("the picked region's mesh is not in the index");
  const auto& target = index->database().entries()[static_cast<std::size_t>(hit.entry)];
  transfer::SwapOptions options;
  options.fuse.elasticity = params.elasticity;
  options.fuse.iterations = params.iterations;
  options.overlap = params.overlap;
  options.fuse.weights = options.align.weights;
  if (!(params.scale > 0) || !std::isfinite(params.scale) || !std::isfinite(params.twist_deg) ||
      !std::isfinite(params.tilt_deg)) {
    throw InputError("the new part's scale must be above 0, its twist and tilt numbers of degrees");
  }
  options.adjust = {params.twist_deg, params.tilt_deg, params.scale};
  // Everything the worker reads is its own copy or shared ownership: the user may paint, undo or
  // rescan the database while it runs.
  Eigen::MatrixXd source = source_descriptor(*snap, nullptr);
  Eigen::MatrixXd target_descriptor = index->descriptor(hit.entry);
  std::shared_ptr<const Mesh> input = mesh_ptr(), target_mesh = target.mesh;
  std::vector<int> sel = selection(), region = hit.vertices;
  swap_error_.clear();
  drop_swap_preview();
  swap_job_.start(history_.key(), [=, source = std::move(source), target_descriptor = std::move(target_descriptor)] {
    SwapOutcome out;
    const auto t0 = std::chrono::steady_clock::now();
    try {
      out.result = transfer::swap_region(*input, source, sel, *target_mesh, target_descriptor, region, options);
    } catch (const std::exception& e) {
      out.error = e.what();
    }
    out.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return out;
  });
}

bool Session::poll_swap() { return take_swap(swap_job_.poll()); }

void Session::wait_swap() { take_swap(swap_job_.wait()); }

bool Session::take_swap(std::optional<SwapOutcome> out) {
  if (!out) return false;
  swap_ms_ = out->ms;
  if (swap_job_.stale(history_.key())) {
    swap_error_ = "the selection changed while the swap ran; swap again";
    return true;
  }
  swap_error_ = out->error;
  if (out->result) swap_ = std::move(out->result);
  changed_answer();
  return true;
}

void Session::compute_swap(const SwapParams& params) {
  start_swap(params);
  wait_swap();
  if (!swap_error_.empty()) throw InputError(swap_error_);
}
void Session::accept_swap() {
  if (!swap_) throw InputError("no swap to accept");
  auto mesh = std::make_shared<const Mesh>(std::move(swap_->mesh));
  swap_.reset();
  results_.reset();
  picked_ = -1;
  changed_answer();
  push("swap", std::move(mesh), {}, {});
}

void Session::cancel_swap() { drop_swap_preview(); }

void Session::drop_swap_preview() {
  if (!swap_) return;
  swap_.reset();
  changed_answer();
}

std::string Session::labeling_stage() const {
  std::lock_guard<std::mutex> lock(label_stage_mutex_);
  return label_stage_;
}

void Session::start_labeling(const fs::path& model_file) {
  if (label_job_.running()) throw InputError("labeling is already running");
  if (!has_mesh()) throw InputError("no mesh is open");
  // Which model: a file, one trained earlier in this session, or one to train now.
  std::shared_ptr<const label::Model> model;
  fs::path train_dir;
  std::vector<std::string> categories;
  std::string key;
  if (!model_file.empty()) {
    model = std::make_shared<const label::Model>(label::load_model(model_file));
  } else {
    const semantic::Database* db = db_.database();
    if (!db) throw InputError("no database to learn labels from (open one, or give a model file)");
    train_dir = db->dir();
    // The mesh's category: its folder inside the database, if it is inside.
    std::error_code ec;
    const fs::path rel = mesh_path().empty() ? fs::path() : fs::relative(mesh_path(), train_dir, ec);
    if (!ec && !rel.empty() && *rel.begin() != ".." && rel.has_parent_path()) {
      categories.push_back(rel.parent_path().generic_string());
    }
    key = fs::absolute(train_dir).lexically_normal().string() + "|" + (categories.empty() ? "" : categories[0]);
    if (const auto found = trained_models_.find(key); found != trained_models_.end()) model = found->second;
  }
  // A swap's result has no file yet: the message then names the mesh as the window shows it.
  if (model && mesh().has_labels())
    label::model_labels_of(*model, mesh().labels(), mesh_path().empty() ? "the open mesh" : mesh_path().string());
  label_error_.clear();
  label_progress_ = 0.0f;
  auto mesh = mesh_ptr();
  auto stage = [this](const std::string& what, float progress) {
    std::lock_guard<std::mutex> lock(label_stage_mutex_);
    label_stage_ = what;
    label_progress_ = progress;
  };
  label_job_.start(history_.key(), [=]() {
    LabelOutcome out;
    try {
      std::shared_ptr<const label::Model> m = model;
      if (!m) {
        label::TrainOptions options;
        // The window labels one mesh at a time, while the user waits: without the pair
        // classifier and nu, training takes a fraction of the time for the same labels
        // (docs/LABELING.md).
        options.joint = false;
        stage("features of the labeled meshes", 0.0f);
        const label::Dataset data = label::load_dataset(
            train_dir, options.features,
            [&](std::size_t done, std::size_t total, const std::string&) {
              stage("features of the labeled meshes", 0.5f * float(done) / float(std::max<std::size_t>(total, 1)));
            },
            categories);
        std::vector<const label::LabeledMesh*> meshes;
        for (const auto& lm : data.meshes) meshes.push_back(&lm);
        if (meshes.empty()) {
          throw InputError("no labeled mesh in " + (train_dir / (categories.empty() ? "" : categories[0])).string() +
                           " to learn labels from");
        }
        const auto names = label::label_space(meshes);
        options.progress = [&](std::size_t done, std::size_t total, const std::string&) {
          stage("training on " + std::to_string(meshes.size()) + " meshes",
                0.5f + 0.35f * float(done) / float(std::max<std::size_t>(total, 1)));
        };
        m = std::make_shared<const label::Model>(label::train(names, label::examples(meshes, names), options));
        out.model = m;
        out.model_key = key;
      }
      stage("features of this mesh", 0.85f);
      const label::PreparedMesh prepared = label::prepare(mesh->to_surface(), m->features);
      stage("graph cut", 0.95f);
      out.labels = label::to_labels(*m, label::apply(*m, prepared).labels);
      stage("done", 1.0f);
    } catch (const std::exception& e) {
      out.error = e.what();
    }
    return out;
  });
}

bool Session::poll_labeling() { return take_labeling(label_job_.poll()); }

void Session::wait_labeling() { take_labeling(label_job_.wait()); }

bool Session::take_labeling(std::optional<LabelOutcome> out) {
  if (!out) return false;
  if (out->model) trained_models_[out->model_key] = out->model;  // a model stays good when stale
  if (label_job_.stale(history_.key())) {
    label_error_ = "the mesh changed while labeling ran; label again";
    return true;
  }
  label_error_ = out->error;
  if (out->labels) {
    auto labeled = std::make_shared<Mesh>(mesh());
    labeled->set_labels(*out->labels);
    // In memory only (a session save writes it beside the session file, as a swap result).
    push("label", std::move(labeled), {}, {});
  }
  return true;
}

void Session::relabel_selection(const std::string& label) {
  if (!has_mesh()) throw InputError("no mesh is open");
  if (label.empty()) throw InputError("relabel: no label name given");
  if (selection().empty()) throw InputError("relabel: paint the faces to relabel first");
  const Mesh& m = mesh();
  Labels labels = m.has_labels() ? m.labels() : Labels{};
  if (labels.face.empty()) labels.face.assign(static_cast<std::size_t>(m.num_faces()), Labels::kNone);
  int index = labels.find(label);
  if (index == Labels::kNone) {
    labels.names.push_back(label);
    index = static_cast<int>(labels.names.size()) - 1;
  }
  std::vector<char> selected(static_cast<std::size_t>(m.num_vertices()), 0);
  for (int v : selection()) selected[static_cast<std::size_t>(v)] = 1;
  int changed = 0;
  for (const auto fh : m.tri().faces()) {
    int in = 0;
    for (const auto vh : m.tri().fv_range(fh)) in += selected[static_cast<std::size_t>(vh.idx())];
    auto& l = labels.face[static_cast<std::size_t>(fh.idx())];
    if (in >= 2 && l != index) {
      l = index;
      ++changed;
    }
  }
  if (changed == 0) throw InputError("relabel: the painted faces already carry " + label);
  auto relabeled = std::make_shared<Mesh>(m);
  relabeled->set_labels(labels);
  push("relabel", std::move(relabeled), {}, {});
}

void Session::export_mesh(const fs::path& path) const {
  if (!has_mesh()) throw InputError("no mesh to export");
  save_mesh_and_labels(mesh(), path);
}

void Session::save(const fs::path& file) const {
  nlohmann::json entries = nlohmann::json::array();
  const auto& all = history_.entries();
  for (std::size_t i = 0; i < all.size(); ++i) {
    const Snapshot& s = all[i];
    fs::path path = s.mesh_path;
    if (path.empty()) {
      // A swap result lives only in memory: it goes beside the session file.
      path = file.parent_path() / (file.stem().string() + "_mesh" + std::to_string(i) + ".ply");
      if (i == 0 || all[i - 1].mesh != s.mesh)
        save_mesh(*s.mesh, path);
      else
        path = entries.back()["mesh"].get<std::string>();
    }
    entries.push_back(
        {{"action", s.action}, {"mesh", path.string()}, {"selection", s.selection}, {"swapped", s.mesh_path.empty()}});
  }
  const nlohmann::json j{{"graft_session", 1},
                         {"mesh", has_mesh() ? mesh_path().string() : std::string()},
                         {"selection", has_mesh() ? selection() : std::vector<int>()},
                         {"history_position", history_.position()},
                         {"brush_radius", brush_radius},
                         {"history", entries}};
  write_text_atomically(file, j.dump(1) + "\n");
}

void Session::restore(const fs::path& file) {
  const std::string text = read_regular_file(file);  // a FIFO or a folder is refused, not waited on
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception&) {
    throw InputError(file.string() + ": not a session file (not valid JSON)");
  }
  if (!j.is_object() || !j.contains("graft_session") || !j.contains("history"))
    throw InputError(file.string() + ": not a session file");
  History h;
  std::shared_ptr<const Mesh> last;
  std::string last_path;
  double radius = brush_radius;
  // Every field is checked for its type and range (json_fields names it): nlohmann's get<int>()
  // of 1e20 is undefined, and a brush of 1e300 or NaN would reach the painting unchecked.
  try {
    const std::string where = file.string() + ": ";
    if (json_fields::integer(j["graft_session"], "graft_session", 1, 1) != 1)
      throw InputError("graft_session is not 1");
    const nlohmann::json& history = j["history"];
    if (!history.is_array()) throw InputError("history is not a list");
    for (std::size_t i = 0; i < history.size(); ++i) {
      const nlohmann::json& e = history[i];
      const std::string name = "history[" + std::to_string(i) + "]";
      const std::string path = json_fields::text(json_fields::member(e, "mesh", name + ".mesh"), name + ".mesh");
      if (!last || path != last_path) {
        last = std::make_shared<const Mesh>(load_mesh(path));
        last_path = path;
      }
      const nlohmann::json& vertices = json_fields::member(e, "selection", name + ".selection");
      if (!vertices.is_array()) throw InputError(name + ".selection is not a list");
      std::vector<int> sel;
      sel.reserve(vertices.size());
      for (const auto& v : vertices)
        sel.push_back(static_cast<int>(json_fields::integer(v, name + ".selection", 0, last->num_vertices() - 1)));
      const bool swapped = e.contains("swapped") && json_fields::boolean(e["swapped"], name + ".swapped");
      h.push(Snapshot{json_fields::text(json_fields::member(e, "action", name + ".action"), name + ".action"), last,
                      swapped ? fs::path() : fs::path(path), std::move(sel)});
    }
    if (h.empty()) throw InputError("the session has no history");
    const int last_entry = static_cast<int>(h.entries().size()) - 1;
    h.set_position(j.contains("history_position")
                       ? json_fields::integer_field(j, "history_position", "history_position", 0, last_entry)
                       : last_entry);
    // The brush is in the current mesh's units: any positive size up to its whole extent.
    if (j.contains("brush_radius")) {
      const double diagonal = bounding_diagonal(*h.current().mesh);
      radius = json_fields::number_field(j, "brush_radius", "brush_radius", 1e-9 * diagonal, diagonal);
    }
  } catch (const InputError& e) {
    throw InputError(file.string() + ": " + e.what());
  } catch (const nlohmann::json::exception&) {
    throw InputError(file.string() + ": not a session file (a field of an unexpected type)");
  }
  brush_radius = radius;
  history_ = std::move(h);
  stroke_.reset();
  results_.reset();
  picked_ = -1;
  swap_.reset();
  changed_answer();
}

}  // namespace graft::gui
