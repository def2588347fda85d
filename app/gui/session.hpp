#pragma once
// The working state of the desktop application, apart from any UI or OpenGL: the current mesh,
// the painted selection, an undo/redo history of every edit, the background database index,
// the fitted ellipsoid with its query results, and the swap preview. The UI reads it and calls
// its edits; the replay scripts and the tests drive it the same way.
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "app/gui/background_index.hpp"
#include "app/gui/background_job.hpp"
#include "app/gui/settings.hpp"
#include "core/label/model.hpp"
#include "core/mesh/mesh.hpp"
#include "core/select/brush.hpp"
#include "core/structure/query.hpp"
#include "core/select/ellipsoid.hpp"
#include "core/select/query.hpp"
#include "core/semantic/database.hpp"
#include "core/transfer/swap.hpp"

namespace graft::gui {

namespace fs = std::filesystem;

// One state of the document: what undo returns to.
struct Snapshot {
  std::string action;                // "open", "paint", "erase", "clear", "swap"
  std::shared_ptr<const Mesh> mesh;  // shared between snapshots until a swap replaces it
  fs::path mesh_path;                // the file the mesh came from (empty after a swap)
  std::vector<int> selection;        // sorted vertex indices
};

// A linear history: edits after the current position are dropped by a new edit.
class History {
 public:
  void push(Snapshot s);
  bool can_undo() const { return position_ > 0; }
  bool can_redo() const { return position_ + 1 < static_cast<int>(entries_.size()); }
  bool undo();
  bool redo();
  bool empty() const { return entries_.empty(); }
  const Snapshot& current() const { return entries_.at(static_cast<std::size_t>(position_)); }
  const std::vector<Snapshot>& entries() const { return entries_; }
  int position() const { return position_; }
  void set_position(int p);
  void clear() {
    entries_.clear();
    position_ = -1;
  }
  HistoryKey key() const { return {entries_.size(), position_}; }

 private:
  std::vector<Snapshot> entries_;
  int position_ = -1;
};

struct QueryOutcome {
  std::string error;
  select::Ellipsoid ellipsoid;
  struct Hit {
    int entry = -1;
    std::string name;
    int region = 0;  // index into the entry's regions
    double area = 0.0;
    double mean_q = 0.0;
    double share = 0.0;  // area / the mesh's area
    std::vector<int> vertices;
    std::vector<std::pair<int, int>> nodes;  // structural: (painted node, its match on this mesh)
    double cost = 0.0;                       // structural: StructuralAnswer::cost (ranks the hits)
  };
  std::vector<Hit> hits;   // every region of every mesh, ranked by select::rank_hits
  double share = 0.0;      // the painted share of its mesh the answers were sized to
  int meshes_without = 0;  // meshes searched that lack the painted meaning (nothing retrieved there)
  double ms = 0.0;
  bool structural = false;  // answered by Reeb-graph matching (Session::structural)
  // The meshes it was answered over: `meshes` of the folder's `total` (fewer while indexing).
  int meshes = 0, total = 0;
  int run = 0;  // Session::index_run() it was asked in (a result over another folder is dropped)
};

class Session {
 public:
  Session();
  ~Session();

  // Loads a mesh (InputError on failure); starts a fresh history with "open".
  void open(const fs::path& path);
  bool has_mesh() const { return !history_.empty(); }
  const Mesh& mesh() const { return *history_.current().mesh; }
  std::shared_ptr<const Mesh> mesh_ptr() const { return history_.current().mesh; }
  const fs::path& mesh_path() const { return history_.current().mesh_path; }
  const std::vector<int>& selection() const { return history_.current().selection; }

  // Counts the changes of what the scene shows: revision() any (the mesh, the selection, a
  // stroke's dab, the history's position, the results, the pick, the swap preview),
  // answer_revision() those of the results, the pick and the swap preview alone. The window
  // redraws its meshes when they move, instead of comparing the state itself.
  std::uint64_t revision() const { return revision_; }
  std::uint64_t answer_revision() const { return answer_revision_; }

  // A brush stroke: every dab's disk, added (or erased) in one history entry.
  void begin_stroke(bool erase);
  void dab(const select::SurfacePoint& p, double radius);
  void end_stroke();                               // pushes the stroke if it changed anything
  const std::vector<int>& live_selection() const;  // during a stroke: with the stroke so far
  void paint(const select::SurfacePoint& p, double radius, bool erase = false);  // one-dab stroke
  void clear_selection();

  bool undo();
  bool redo();
  const History& history() const { return history_; }
  void goto_history(int position);

  // The database (indexed in the background). Every snapshot's entries are a prefix of the
  // folder's meshes in the same order, so a result's entry numbers stay valid in later snapshots
  // of the same folder; start_index() (a new folder) drops the results.
  BackgroundIndex& database() { return db_; }
  const BackgroundIndex& database() const { return db_; }
  void start_index(const fs::path& dir, semantic::DatabaseOptions options = {}, int hold = -1);
  int index_run() const { return index_run_; }

  // Fit + query on a worker thread; poll_query() each frame collects it.
  void start_query();
  bool query_running() const { return query_.running(); }
  bool poll_query();  // true when a result just arrived
  void wait_query();
  const std::optional<QueryOutcome>& results() const { return results_; }
  int picked() const { return picked_; }
  void pick_result(int n);  // -1: none

  // The swap of the selection by the picked region, into a preview, on a worker thread (a swap of
  // PSB sizes takes long enough to stall the window): start_swap() checks the inputs (throws
  // InputError) and returns; poll_swap() each frame collects the preview, or the error in
  // swap_error(). A result that arrives after the selection or mesh changed is dropped.
  void start_swap(const SwapParams& params);
  bool swap_running() const { return swap_job_.running(); }
  bool poll_swap();  // true when the job just ended (preview or error)
  void wait_swap();
  const std::string& swap_error() const { return swap_error_; }
  double swap_ms() const { return swap_ms_; }
  void compute_swap(const SwapParams& params);  // start + wait; throws InputError on failure
  const std::optional<transfer::SwapResult>& swap_preview() const { return swap_; }
  void accept_swap();
  void cancel_swap();

  // Learned labeling of the current mesh (core/label) on a worker thread. The model
  // comes from `model_file` (`graft label train`), or, when that is empty, is trained now on
  // the labeled meshes of the database folder that holds the mesh (its category), or of the
  // whole database when the mesh is not inside it; a trained model is kept for the session.
  // start_labeling() checks the inputs (throws InputError); poll_labeling() each frame
  // collects the labels into a "label" history entry, or the error in labeling_error(). A
  // result that arrives after the mesh changed is dropped.
  void start_labeling(const fs::path& model_file = {});
  bool labeling_running() const { return label_job_.running(); }
  bool poll_labeling();  // true when the job just ended
  void wait_labeling();
  float labeling_progress() const { return label_progress_.load(); }  // 0..1
  std::string labeling_stage() const;
  const std::string& labeling_error() const { return label_error_; }
  // Brush correction: the faces with at least two corners in the selection get `label` (a name
  // the mesh lacks is added), as one "relabel" history entry; the selection is cleared.
  // Throws InputError for an empty selection or name.
  void relabel_selection(const std::string& label);

  // Export the current mesh with its labels (atomic).
  void export_mesh(const fs::path& path) const;

  // Session file (JSON, atomic): mesh path, selection, history (paths, selections, position).
  void save(const fs::path& file) const;
  void restore(const fs::path& file);  // throws InputError

  // ---- The structural mode's graph and labels (session_structure.cpp)
  // The open mesh's Reeb graph, or null until it is built: the first call for a mesh state starts
  // the build on a worker (0.1-0.6 s for a PSB mesh), a later one returns it once done.
  std::shared_ptr<const structure::ReebGraph> mesh_graph();
  void wait_mesh_graph();  // blocks until the open mesh's graph is there (scripts)
  const std::string& mesh_graph_error() const { return mesh_graph_error_; }
  // A database mesh's graph, built once and kept (shared with the structural query).
  std::shared_ptr<const structure::ReebGraph> entry_graph(int entry);
  // "Label from this mesh": every face of the open mesh gets the label that most of its Reeb
  // node's matched node on the picked result's mesh carries (structure::transfer_labels; the open
  // mesh's own labels are never read), as a "label" history entry, on a worker. start_label_from()
  // checks the inputs (throws InputError: no pick, or the picked mesh has no labels);
  // poll_label_from() each frame collects it, or the error in label_from_error().
  void start_label_from();
  bool label_from_running() const { return label_from_job_.running(); }
  bool poll_label_from();  // true when the job just ended
  void wait_label_from();
  const std::string& label_from_error() const { return label_from_error_; }
  const std::string& label_from_report() const { return label_from_report_; }  // what the last one did

  // How the answers are sized (select::AnswerOptions: scale below 1 precise, above 1 loose).
  select::AnswerOptions answer;
  // Match by structure (core/structure: Reeb graphs of the painted mesh and of each database
  // mesh, matched) instead of by the semantic descriptor: needs labels on neither side.
  bool structural = false;
  double brush_radius = 0.05;                     // in mesh units
  double brush_fraction = kDefaultBrushFraction;  // the radius a newly opened mesh gets, times its
                                                  // bounding box diagonal
  double diagonal() const { return diagonal_; }   // of the open mesh (0 without one)

 private:
  void start_structural_query();  // start_query with `structural` set
  void push(std::string action, std::shared_ptr<const Mesh> mesh, fs::path path, std::vector<int> selection);
  // Marks a change of the scene (changed_answer: of the results, the pick or the swap preview).
  void changed() { ++revision_; }
  void changed_answer() {
    ++revision_;
    ++answer_revision_;
  }
  void drop_swap_preview();  // and marks the change, if there was one
  // The current mesh's descriptor in the label space of `index` (a snapshot's).
  Eigen::MatrixXd source_descriptor(const IndexSnapshot& index, int* entry) const;

  History history_;
  std::optional<select::Selection> stroke_;
  bool stroke_erase_ = false;
  std::vector<int> stroke_view_;
  BackgroundIndex db_;
  int index_run_ = 0;
  std::uint64_t revision_ = 0, answer_revision_ = 0;
  BackgroundJob<QueryOutcome> query_;
  // The database meshes' Reeb graphs, kept across structural queries (by path).
  std::shared_ptr<structure::GraphCache> graphs_ = std::make_shared<structure::GraphCache>();
  std::optional<QueryOutcome> results_;
  int picked_ = -1;
  std::optional<transfer::SwapResult> swap_;
  struct SwapOutcome {
    std::optional<transfer::SwapResult> result;
    std::string error;
    double ms = 0.0;
  };
  BackgroundJob<SwapOutcome> swap_job_;
  std::string swap_error_;
  double swap_ms_ = 0.0;
  double diagonal_ = 0.0;
  struct LabelOutcome {
    std::optional<Labels> labels;
    std::string error;
    std::shared_ptr<const label::Model> model;  // trained for the session, to keep
    std::string model_key;
  };
  std::string label_error_;
  std::atomic<float> label_progress_{0.0f};
  mutable std::mutex label_stage_mutex_;
  std::string label_stage_;
  std::map<std::string, std::shared_ptr<const label::Model>> trained_models_;  // by database folder + category
  // Last: it is destroyed first, so the labeling worker ends before the members its progress
  // callback writes.
  BackgroundJob<LabelOutcome> label_job_;

  struct GraphOutcome {
    std::shared_ptr<const Mesh> mesh;  // the state it is the graph of
    std::shared_ptr<const structure::ReebGraph> graph;
    std::string error;
  };
  GraphOutcome mesh_graph_;
  std::string mesh_graph_error_;
  BackgroundJob<GraphOutcome> mesh_graph_job_;
  struct LabelFromOutcome {
    std::optional<Labels> labels;
    std::string error, report;
  };
  BackgroundJob<LabelFromOutcome> label_from_job_;
  std::string label_from_error_, label_from_report_;
  bool take_mesh_graph(std::optional<GraphOutcome> out);
  bool take_label_from(std::optional<LabelFromOutcome> out);

  // Collect a finished job's result (nothing: still running); true when one was collected.
  bool take_query(std::optional<QueryOutcome> out);
  bool take_swap(std::optional<SwapOutcome> out);
  bool take_labeling(std::optional<LabelOutcome> out);
};

}  // namespace graft::gui
