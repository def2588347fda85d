#pragma once
// The database query (Léon et al. 2016, Sec. 5.3): a vertex of any mesh is retrieved iff its
// descriptor lies inside the ellipsoid (q < 1). Retrieved vertices form connected regions, ranked.
#include <functional>
#include <memory>
#include <vector>

#include "core/select/ellipsoid.hpp"
#include "core/select/placement.hpp"
#include "core/semantic/database.hpp"
#include "core/semantic/store.hpp"

namespace graft::select {

struct Region {
  std::vector<int> vertices;  // sorted
  double area = 0.0;          // sum of vertex areas (a third of incident faces)
  double mean_q = 0.0;        // how deep inside the ellipsoid, 0 = at its center
};

struct MeshResult {
  int entry = -1;  // index into Database::entries()
  int vertex_count = 0;
  std::vector<int> selected;    // every retrieved vertex, sorted
  std::vector<Region> regions;  // connected components of `selected`, largest first
  bool rejected = false;        // nothing retrieved: outside the ellipsoid, or the mesh lacks the meaning
  bool placement = false;       // the placement prior ranked this mesh's answer (AnswerOptions)
};

// What the query knows of the painted region besides its ellipsoid: how much of its mesh it
// covers and which labels it lies on. Sized answers use both.
struct Painted {
  double share = 0.0;       // painted area / area of its mesh, in (0, 1]
  int pieces = 1;           // its connected pieces (both hands painted: 2); each answer region
                            // is sized like one piece, share / pieces
  std::vector<int> labels;  // label-space columns it lies on (a fifth of its faces' area or more)
  // Every one of those labels painted whole (nine tenths of its area or more): the painting asks
  // for those parts, and each mesh answers with its own parts of the labels in `whole`.
  bool whole_labels = false;
  // Every label painted whole, those holding less than a fifth of the painting too (the whole
  // mesh painted: all of them, so that each mesh answers with all of itself).
  std::vector<int> whole;
  // Where it sits on its mesh (core/select/placement.hpp), for the placement prior; invalid
  // unless painted_region was asked for it.
  PaintedPlacement placement;
};
// `descriptor` is the source's normalized descriptor in the database's label space. With
// `with_placement`, the painting's placement too (a pass over the mesh's faces and its labels'
// parts: asked for only where the placement prior is used, not on every brush stroke).
Painted painted_region(const Mesh& mesh, const Eigen::MatrixXd& descriptor, const std::vector<int>& selection,
                       bool with_placement = false);

// How large an answer is on each mesh.
enum class Extent {
  Share,      // Graft's default: the lowest-q vertices, grown as connected regions until each covers
              // the painted share of its mesh (times `scale`); several regions where the meaning
              // occurs several times (both hands). A mesh that has none of the labels the painted
              // region lies on retrieves nothing.
  Ellipsoid,  // the paper's Sec. 5.3: every vertex with q < 1
};
inline constexpr Extent kDefaultExtent = Extent::Share;
const char* to_string(Extent e);
Extent parse_extent(const std::string& name);  // "share" | "ellipsoid"; throws InputError

struct AnswerOptions {
  Extent extent = kDefaultExtent;
  // Share only. The size of each region as a multiple of the painted share: below 1 precise
  // (the most similar core), above 1 loose (the window's precise-loose slider).
  double scale = 1.0;
  // Another region is a further occurrence of the meaning (the other hand) when, at the level of q
  // where the first region reaches its size, it already covers this fraction of that size.
  // Chosen on the generated database (docs/RETRIEVAL.md).
  double instance_fraction = 0.5;
  // Share only: no axis longer than this (normalized descriptor units) when ranking by q. The fit
  // separates the painting from its ring, so a dimension that does not vary there gets a huge
  // axis and is ignored; yet it is what tells the chest (near the neck) from the rump. 0 = off.
  double axis_cap = 0.0;
  // Share only, an experiment (off): the answer keeps to the vertices on the labels the painting
  // lies on (d_l = 0 for one of Painted::labels). The fit leaves free a dimension that is 0 over
  // both the painting and its ring (a disk at a tail's tip), so the lowest q can lie off the label.
  bool keep_to_labels = false;
  // Skip the meshes' vertex blocks whose descriptor ranges cannot reach the answer (the same
  // answer; off only to measure the full scan against it).
  bool prune = true;
  // Share only: the placement prior (core/select/placement.hpp). Each target vertex is ranked by
  // q + w |x - p|^2 / s^2, x its normalized position, p the painted placement mapped onto the
  // target (the nearer of the mapped points), s^2 the painted radius squared plus the floor
  // squared (normalized units). 0 = off; a mesh that shares fewer than three labels with the
  // painting's gets no prior (map_placement).
  // The default (w = 2, cap 0.1, the part frame) was chosen on PSB Human + FourLeg and the
  // generated database (docs/RETRIEVAL.md).
  double placement_weight = 2.0;
  double placement_floor = 0.0;
  // No vertex pays more than w cap^2 / s^2 (0 = no cap): far places all pay alike, so that the
  // prior tells near from far without ranking the far ones.
  double placement_cap = 0.1;
  PlacementFrom placement_from = PlacementFrom::Part;
};

// What a label the target mesh lacks means for a query (a FourLeg without a tail, a Human
// ellipsoid queried over an Airplane). Unreachable values (a component the label is not on) are
// always "far": that vertex is nowhere near the label.
enum class AbsentLabel {
  Skip,  // the dimension is left out of q for that mesh (the author's code), but a mesh that
         // has none of the ellipsoid's constrained labels retrieves nothing (the author's code
         // would retrieve all of it: q = 0 everywhere)
  Far,   // the distance is the mesh's largest finite normalized distance: as far as anything gets
};
// The default, chosen by the retrieval evaluation (docs/RETRIEVAL.md).
inline constexpr AbsentLabel kDefaultAbsent = AbsentLabel::Skip;
const char* to_string(AbsentLabel a);
AbsentLabel parse_absent(const std::string& name);  // "skip" | "far"; throws InputError

// One retrieved region in a list ranked across the database.
struct Hit {
  int entry = -1;   // index into Database::entries()
  int region = -1;  // index into that mesh's MeshResult::regions
  double area = 0.0;
  double share = 0.0;  // the region's area over its mesh's
  double mean_q = 0.0;
};
// Every region of `results` but those of entry `skip` (the source itself): the closest share of
// its mesh to the painted share first (a whole quadruped is no match for a painted chest even when
// the ellipsoid takes it in), then the deepest (lowest mean q). `graft query`, the evaluation and
// the window all rank this way.
class QueryIndex;
std::vector<Hit> rank_hits(const std::vector<MeshResult>& results, const QueryIndex& index, double painted_share,
                           int skip = -1);
// The same with each entry's surface area given by `total_area`.
std::vector<Hit> rank_hits(const std::vector<MeshResult>& results, const std::function<double(int)>& total_area,
                           double painted_share, int skip = -1);

// One labeled mesh as a query scans it, wherever its arrays live (a QueryIndex's own memory or a
// mapped store): a column of floats per dimension of the label space, the ranges that let the
// query skip the mesh or a block of its vertices, vertex areas and adjacency for the regions.
// The columns hold their rows in cluster order (slot k is vertex cluster_vertices[k]), so that
// one block's values are contiguous, and so do the adjacency (slot -> neighbouring slots) and
// the vertex areas.
struct MeshView {
  int entry = -1;
  long n = 0;
  std::vector<const float*> column;  // per dimension, by slot; null: the mesh lacks the label (every value `far`)
  float far = 1.0f;
  std::vector<char> present;                         // per dimension: the mesh has a finite value there
  std::vector<double> lo, hi;                        // per dimension: range of the column
  long clusters = 0;                                 // blocks of semantic::kStoreClusterSize vertices
  const int* cluster_vertices = nullptr;             // semantic::descriptor_cluster_order: slot -> vertex
  const int* vertex_slot = nullptr;                  // its inverse: vertex -> slot
  std::vector<const float*> cluster_lo, cluster_hi;  // per dimension (null with `column`): per block
  const double* areas = nullptr;
  double total_area = 0.0;
  const int* adjacency_offset = nullptr;
  const int* adjacency = nullptr;
  // For the placement prior (null: none): the mesh's label frame and its normalized vertex
  // positions, x, y and z by slot, with each block's box per axis (semantic::position_boxes),
  // which bounds the prior over a block without reading its positions.
  const PlacementFrame* frame = nullptr;
  const float* position[3] = {nullptr, nullptr, nullptr};
  const float* position_lo[3] = {nullptr, nullptr, nullptr};
  const float* position_hi[3] = {nullptr, nullptr, nullptr};
};

// Every labeled mesh of a database prepared for fast queries: descriptors laid out in the
// database's label space and normalized once, with their bounding boxes for the cheap per-mesh
// rejection, and vertex areas for the regions.
class QueryIndex {
 public:
  // Experiments of the evaluation, off by default (docs/RETRIEVAL.md says what they scored): more
  // dimensions beside the label distances. Not cached, and meshes outside the database cannot be
  // laid out this way, so neither the window nor `graft query` uses them.
  enum class Extra {
    None,
    // One more dimension per label: the distance along mesh edges to the nearest tip of that
    // label (find_landmarks' `tip:`), normalized by its largest value on the mesh.
    Tips,
    // kBallScales more: the area of the edge-distance ball of radius rho around each vertex over
    // pi rho^2, rho = kBallRadii[i] * sqrt(mesh area): an intrinsic measure of the shape at that
    // scale (below 1 on caps and tips, above 1 in saddles such as an armpit), independent of
    // the labels, so that it can tell apart places the label distances see alike.
    Balls,
    // Every label distance divided by its largest value over the part the vertex lies on (a
    // connected piece of one label) instead of over the mesh: the middle of a forearm is 0.5
    // of the way from the hand on every mesh, whatever the forearm's length against the body's.
    // `PartBoth` keeps the mesh-normalized distances beside them.
    Part,
    PartBoth,
    // core/select/extra_dims.hpp: the approximate average geodesic distance (1 more), the
    // symmetry plane's distance and normal angle (2 more), the edge distance to the symmetry
    // plane's midline (1 more), and each of them beside `Tips`.
    Agd,
    Mirror,
    Midline,
    TipsAgd,
    TipsMirror,
    TipsMidline,
    // second_part_columns: per label, the distance to its second-nearest part (labels more).
    Second,
    TipsSecond,
    // semantic::spectral_signature (core/semantic/descriptor_spectral.hpp): the heat or the wave
    // kernel signature at SpectralOptions::scales scales (that many more), alone and beside `Tips`.
    Hks,
    Wks,
    TipsHks,
    TipsWks,
  };
  // The dimensions beside `labels` label distances that `extra` adds.
  static int extra_columns(Extra extra, int labels);
  static constexpr int kBallScales = 2;
  static constexpr double kBallRadii[kBallScales] = {0.05, 0.1};
  QueryIndex(const semantic::Database& db, semantic::Normalization normalization = semantic::kDefaultNormalization,
             AbsentLabel absent = kDefaultAbsent, Extra extra = Extra::None);
  QueryIndex(const QueryIndex&) = delete;  // the views point into the prepared arrays
  QueryIndex& operator=(const QueryIndex&) = delete;

  // Throws InputError if the database holds no labeled mesh.
  // The paper's answer (q < 1 everywhere):
  std::vector<MeshResult> query(const Ellipsoid& ellipsoid, bool with_regions = true) const;
  // The answer sized by `options` (Extent::Share needs `painted`).
  std::vector<MeshResult> query(const Ellipsoid& ellipsoid, const Painted& painted, const AnswerOptions& options,
                                bool with_regions = true) const;
  // One entry's answer with its regions.
  MeshResult query_one(const Ellipsoid& ellipsoid, int entry, const Painted& painted,
                       const AnswerOptions& options) const;
  // Retrieved vertices of one entry (sorted, no regions), for evaluation loops.
  std::vector<int> query_entry(const Ellipsoid& ellipsoid, int entry) const;
  std::vector<int> query_entry(const Ellipsoid& ellipsoid, int entry, const Painted& painted,
                               const AnswerOptions& options) const;

  // The normalized, aligned descriptor of an entry (vertices x label space).
  const Eigen::MatrixXd& descriptor(int entry) const;
  const std::vector<double>& vertex_areas(int entry) const;
  double total_area(int entry) const;
  // The placement prior's frame of an entry, and its vertex v's normalized position.
  const PlacementFrame& placement_frame(int entry) const;
  Eigen::Vector3d normalized_position(int entry, int v) const;
  const semantic::Database& database() const { return db_; }
  semantic::Normalization normalization() const { return normalization_; }
  AbsentLabel absent() const { return absent_; }
  int dims() const {
    const int labels = static_cast<int>(db_.label_space().size());
    return labels + extra_columns(extra_, labels);
  }

 private:
  struct Prepared {
    int entry = -1;
    Eigen::MatrixXd descriptor;  // +inf where absent or unreachable (what a fit on this mesh sees)
    Eigen::MatrixXf values;  // the same, infinities replaced by the mesh's "far" value, rows by slot: what queries scan
    std::vector<int> cluster_vertices;             // semantic::descriptor_cluster_order
    std::vector<int> vertex_slot;                  // its inverse
    std::vector<float> cluster_lo, cluster_hi;     // dims x clusters of kStoreClusterSize vertices
    std::vector<double> areas;                     // by vertex
    std::vector<double> slot_areas;                // by slot, for the view
    std::vector<int> adjacency_offset, adjacency;  // slot -> neighbouring slots (CSR), for sized regions
    PlacementFrame frame;                          // the placement prior's
    Eigen::MatrixX3f position;                     // normalized, by slot
    std::vector<float> position_lo, position_hi;   // 3 x clusters
    MeshView view;                                 // over the arrays above
  };
  MeshResult result_of(const Prepared& p, const Ellipsoid& e, const Painted& painted, const AnswerOptions& options,
                       bool with_regions) const;

  const semantic::Database& db_;
  semantic::Normalization normalization_;
  AbsentLabel absent_;
  Extra extra_ = Extra::None;
  std::vector<Prepared> prepared_;
  std::vector<int> slot_of_entry_;
};

// The query over a database store (semantic::Store): the same answers as a QueryIndex over the
// same database with the default normalization (tests/select_store_test.cpp compares them), read
// from the mapped segments without loading a mesh. Entries are the store's, in its order; a mesh
// from outside (the source of a query) can be added after them.
class StoreIndex {
 public:
  explicit StoreIndex(const semantic::Store& store, AbsentLabel absent = kDefaultAbsent);

  // Lays `mesh` (labeled) out with the others; the label space grows by its new labels. Returns
  // its entry index (after the store's entries).
  int add(const Mesh& mesh, const semantic::Descriptor& descriptor);

  int num_entries() const { return static_cast<int>(meshes_.size()); }
  // Null for entries that are not ready, broken or unlabeled.
  const semantic::StoredMesh* stored(int entry) const { return meshes_.at(static_cast<std::size_t>(entry)); }
  const std::vector<std::string>& label_space() const { return label_space_; }
  int dims() const { return static_cast<int>(label_space_.size()); }
  int num_labeled() const { return static_cast<int>(views_.size()); }
  double total_area(int entry) const;
  // The answer of every labeled entry, as QueryIndex::query gives it.
  std::vector<MeshResult> query(const Ellipsoid& ellipsoid, const Painted& painted, const AnswerOptions& options,
                                bool with_regions = true) const;

 private:
  void rebuild_views();

  AbsentLabel absent_;
  std::vector<const semantic::StoredMesh*> meshes_;
  std::vector<std::vector<std::uint64_t>> added_;  // encoded entries of added meshes (8-byte aligned)
  std::vector<std::unique_ptr<semantic::StoredMesh>> added_meshes_;
  std::vector<std::string> label_space_;
  std::vector<MeshView> views_;
  std::vector<PlacementFrame> frames_;  // per view: its stored frame laid into the label space
};

// The donor of a swap: a selection painted on database entry `source` queried on entry `goal`,
// as many answer regions as the selection has pieces (both hands for both hands), the deepest
// (least mean q) first; their vertices, sorted. Empty when the goal has none of the labels the
// painting lies on. `fit_ms` and `query_ms` receive the two steps' times when given.
std::vector<int> donor_region(const QueryIndex& index, int source, const std::vector<int>& selection, int goal,
                              const FitOptions& fit = {}, double* fit_ms = nullptr, double* query_ms = nullptr);

}  // namespace graft::select
