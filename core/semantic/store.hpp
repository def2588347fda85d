#pragma once
// The database store (docs/STORE.md): what a query over a database reads, kept in a few large
// memory-mapped segment files so that opening a database of thousands of meshes reads no mesh
// and builds no index. Per mesh: the descriptor normalized the default way (float32, +inf
// replaced by the mesh's "far" value: exactly the values the query scans) stored cluster by
// cluster (descriptor_cluster_order), its per-label range, per-cluster ranges for pruning, vertex
// areas and the vertex adjacency (for the answer's connected regions).
//
// Segments are immutable once written (atomically); an update writes new segments for the meshes
// that are new or changed and, when most of an old segment is dead, copies its live entries into a
// new one. The newest segment's entry of a path wins. A mesh is fresh while the sizes and dates of
// its file and its label files are those recorded. A segment whose header or table is damaged is
// dropped whole; an entry whose checksum or contents fail the checks is dropped alone; both are
// indexed again by the next update. A killed update leaves the segments it finished.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/semantic/database.hpp"

namespace graft::semantic {

// Bumped whenever the segment layout or what an entry holds changes (segments of another version
// are dropped and indexed again). 2: values and adjacency in cluster order, with the vertex ->
// slot map. 3: clusters of 64 vertices (512 before), vertex areas in cluster order too. 4: the
// placement prior's data (normalized vertex positions by slot, their per-cluster boxes, the
// label frame).
inline constexpr std::uint32_t kStoreFormatVersion = 4;
// The first eight bytes of an entry ("GRFTMESH").
inline constexpr std::uint64_t kStoreEntryMagic = 0x4853454d54465247ull;
// Vertices per cluster: one block of the query's scan. Small, so that a block's box is tight and
// a query computes little more than the vertices its answer needs (docs/STORE.md, measured).
inline constexpr int kStoreClusterSize = 64;

// The clusters of a mesh's vertices: a permutation whose consecutive blocks of kStoreClusterSize
// are the leaves of a median split in descriptor space (the widest dimension each time), so
// that each block's box is tight and the query can reject it. Vertex order on a mesh is no guide
// (a remeshed surface numbers its vertices in no spatial order). `columns`: `dims` pointers to n
// floats each.
std::vector<std::int32_t> descriptor_cluster_order(const std::vector<const float*>& columns, int n);

// One mesh file as the store keeps it. The arrays point into a mapped segment (or into the
// caller's buffer for decode_stored_mesh) and live as long as it.
struct StoredMesh {
  enum Status : std::uint32_t { Labeled = 0, Unlabeled = 1, Broken = 2 };
  std::string path;         // relative to the database folder, '/'-separated
  std::uint64_t stamp = 0;  // file_stamp() when indexed
  std::uint64_t key = 0;    // descriptor_key() of the mesh
  Status status = Broken;
  std::string message;  // Broken: the error; otherwise the load warnings, one per line
  int num_vertices = 0;
  int num_faces = 0;
  std::vector<std::string> labels;  // label keys (lower-cased), sorted: one column each
  float far = 1.0f;                 // what +inf became
  double total_area = 0.0;
  const double* areas = nullptr;  // num_vertices, by slot (row k is vertex cluster_vertices[k])
  // num_vertices x labels, column-major, rows in cluster order: row k is vertex
  // cluster_vertices[k], so that a cluster's values are contiguous and a query that computes a
  // few clusters reads only those (in vertex order it touched nearly every cache line).
  const float* values = nullptr;
  const float* lo = nullptr;  // per label: range of the column
  const float* hi = nullptr;
  const std::uint8_t* present = nullptr;           // per label: some vertex has a finite distance to it
  int num_clusters = 0;                            // ceil(num_vertices / kStoreClusterSize)
  const std::int32_t* cluster_vertices = nullptr;  // descriptor_cluster_order: cluster c is [c * size, (c + 1) * size)
  const std::int32_t* vertex_slot = nullptr;       // its inverse: the row of vertex v in `values`
  const float* cluster_lo = nullptr;               // labels x clusters: [l * num_clusters + c]
  const float* cluster_hi = nullptr;
  const std::int32_t* adjacency_offset = nullptr;  // num_vertices + 1, by slot
  const std::int32_t* adjacency = nullptr;         // by slot: the slots of the neighbours, in OpenMesh's vv order
  // The placement prior's (labeled entries; core/semantic/placement_frame.hpp): the normalized
  // vertex positions, 3 x num_vertices column-major (x, y, z), by slot; per cluster their box,
  // 3 x num_clusters ([axis * num_clusters + c]); the label frame, per label its part count,
  // its centroid and area (labels x 4 doubles: x, y, z, area), and the parts of every label in
  // label order (num_frame_parts x 4), largest first within a label.
  const float* position = nullptr;
  const float* position_lo = nullptr;
  const float* position_hi = nullptr;
  const std::uint32_t* frame_part_count = nullptr;
  const double* frame_label = nullptr;
  const double* frame_part = nullptr;
  std::uint32_t num_frame_parts = 0;

  bool labeled() const { return status == Labeled; }
  std::size_t bytes = 0;          // the encoded entry's size
  const char* encoded = nullptr;  // and where it starts
};

// The box of each block of kStoreClusterSize consecutive slots of `x` (3 columns of n floats):
// lo and hi hold 3 x clusters, [axis * clusters + c]. The store keeps them and the in-memory
// query computes them, with this one function, so that both prune alike.
void position_boxes(const float* const x[3], int n, float* lo, float* hi);

// The checksum of entries and tables: word-at-a-time in four lanes, since the store is checked at
// every open and must be checked near memory speed (the cache's FNV-1a goes byte by byte).
std::uint64_t store_checksum(const char* data, std::size_t size);

// Sizes and modification times of a mesh file and the label files load_mesh may read beside it.
std::uint64_t file_stamp(const fs::path& mesh_path);

// An entry's bytes (8-byte aligned blocks). `descriptor` is null unless the mesh is labeled;
// `mesh` is null for a broken file.
std::string encode_stored_mesh(const std::string& path, std::uint64_t stamp, std::uint64_t key, const Mesh* mesh,
                               const Descriptor* descriptor, StoredMesh::Status status, const std::string& message);
// Reads an entry from `data` (8-byte aligned, kept alive by the caller). Every size, index and
// value is checked; false with `why` set when anything is off.
bool decode_stored_mesh(const char* data, std::size_t size, StoredMesh& out, std::string* why = nullptr);

// A segment file's bytes from entries already encoded.
std::string encode_store_segment(std::uint64_t sequence, geodesic::Method method,
                                 const std::vector<std::string>& entries);
// The entries of a segment's bytes that pass their checks; `rejected` counts those that do not
// (every entry when the header or the table is damaged) and `why` says what was wrong first.
// `data` must be 8-byte aligned.
std::vector<StoredMesh> decode_store_segment(const char* data, std::size_t size, geodesic::Method method,
                                             std::uint64_t* sequence, int* rejected, std::string* why);

struct StoreOptions {
  DatabaseOptions database;                // method, cache folder, threads, progress (per mesh indexed)
  std::size_t segment_bytes = 256u << 20;  // a segment is closed once its entries reach this size
  int batch = 16;                          // meshes indexed together before they join a segment
  // Meshes and descriptors already in memory (`graft index` opens the database first): taken
  // from here, by path, instead of being loaded again.
  const Database* loaded = nullptr;
};

// What an update did.
struct StoreReport {
  std::vector<std::string> indexed;  // relative paths loaded and written again (new, changed, rejected)
  int kept = 0;                      // entries served as they were
  int removed = 0;                   // entries of files no longer in the folder
  int rejected = 0;                  // entries dropped by their checks (corrupt, truncated)
  int segments_written = 0;
  int segments_removed = 0;
  std::vector<std::string> notes;  // why entries or segments were dropped
};

class Store {
 public:
  struct Entry {
    fs::path path;                     // as Database::scan gives it
    const StoredMesh* mesh = nullptr;  // null: not in the store, or stale
  };

  // Opens what the store of `dir` holds (no indexing): entries of changed or new files have no
  // mesh. Throws InputError if `dir` is not a folder or holds no mesh file.
  static Store open(const fs::path& dir, const StoreOptions& options = {}, StoreReport* report = nullptr);
  // Opens and brings the store up to date: indexes what is new, changed or rejected (in batches,
  // each batch joining a segment; segments are written atomically), forgets removed files.
  static Store update(const fs::path& dir, const StoreOptions& options = {}, StoreReport* report = nullptr);

  const fs::path& dir() const { return dir_; }
  // Where the segments of `dir`'s store live (under the descriptor cache folder).
  static fs::path folder_for(const fs::path& dir, const DatabaseOptions& options);
  const fs::path& folder() const { return folder_; }
  // One per mesh file of the scan, sorted by path.
  const std::vector<Entry>& entries() const { return entries_; }
  const std::vector<std::string>& skipped() const { return skipped_; }
  // Entries with a fresh stored mesh.
  int num_ready() const;
  int num_labeled() const;
  long total_labeled_vertices() const;
  // Lower-cased label names of the labeled entries, sorted (Database::label_space's).
  std::vector<std::string> label_space() const;
  std::size_t mapped_bytes() const;

 private:
  struct Segment;
  static Store load(const fs::path& dir, const StoreOptions& options, bool index, StoreReport* report);

  fs::path dir_, folder_;
  std::vector<std::shared_ptr<Segment>> segments_;
  std::vector<Entry> entries_;
  std::vector<std::string> skipped_;
};

}  // namespace graft::semantic
