#pragma once
// A database of labeled meshes: a folder scanned recursively, every mesh loaded and its
// descriptor computed (or read from the cache) in parallel, with progress. Labels are matched
// across meshes by name, case-insensitively; the union of names is the database's label space.
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "core/semantic/cache.hpp"
#include "core/semantic/descriptor.hpp"
#include "core/util/progress.hpp"

namespace graft::semantic {

struct DatabaseOptions {
  geodesic::Method method = geodesic::Method::Exact;  // how descriptors are computed
  bool use_cache = true;                              // read and write the descriptor cache
  fs::path cache_dir;                                 // empty: default_cache_dir()
  int threads = 0;                                    // 0: every core
  ProgressFn progress;                                // called once per mesh indexed
};

struct DatabaseEntry {
  fs::path path;
  std::string error;                             // why it could not be loaded; empty when fine
  std::vector<std::string> warnings;             // what loading noticed
  std::shared_ptr<const Mesh> mesh;              // null when `error` is set
  std::shared_ptr<const Descriptor> descriptor;  // null for unlabeled meshes
  std::vector<int> label_index;                  // own label -> index in the database label space
  double load_ms = 0.0;
  double descriptor_ms = 0.0;  // 0 when read from the cache
  bool from_cache = false;

  bool labeled() const { return descriptor != nullptr; }
};

class Database {
 public:
  // Every mesh file under `dir` (recursive), sorted by path. Throws InputError if `dir` is not a
  // folder. What looks like a mesh but cannot be one (a folder named x.off, a FIFO, a dangling
  // link) and folders that cannot be read are listed in `skipped`, one "PATH: why" each.
  static std::vector<fs::path> scan(const fs::path& dir, std::vector<std::string>* skipped = nullptr);

  // Loads and indexes every mesh of `dir`. Broken files become entries with an error (and a
  // warning), never an exception; a folder without meshes is an InputError.
  static Database open(const fs::path& dir, const DatabaseOptions& options = {});

  // One mesh file loaded and its descriptor taken from the cache or computed (what `open` does
  // for each file): a broken file comes back with `error` set, never an exception.
  static DatabaseEntry load_entry(const fs::path& file, const DatabaseOptions& options);
  // A database of entries loaded already (load_entry), in their order, with its label space: the
  // window builds one over the meshes indexed so far while the rest are still loading.
  static Database from_entries(fs::path dir, std::vector<DatabaseEntry> entries, std::vector<std::string> skipped = {});

  // Indexes a single mesh already in memory (used for the source of a query when it is not in
  // the database). The entry's label_index refers to this database's label space, extended if
  // the mesh has new labels.
  const DatabaseEntry& add(std::shared_ptr<const Mesh> mesh, const DatabaseOptions& options = {});

  const fs::path& dir() const { return dir_; }
  const std::vector<DatabaseEntry>& entries() const { return entries_; }
  // What the scan passed over, one "PATH: why" each (see scan).
  const std::vector<std::string>& skipped() const { return skipped_; }
  // Lower-cased label names, sorted: the dimensions descriptors are compared in.
  const std::vector<std::string>& label_space() const { return label_space_; }
  int num_labeled() const;
  long total_labeled_vertices() const;
  // The entry whose file is `path` (compared canonically), or null.
  const DatabaseEntry* find(const fs::path& path) const;

 private:
  void rebuild_label_space();

  fs::path dir_;
  std::vector<DatabaseEntry> entries_;
  std::vector<std::string> label_space_;
  std::vector<std::string> skipped_;
};

// A descriptor laid out in a label space: one column per name of `space` (lower-cased), scaled by
// `normalization`; +inf in columns of labels the mesh lacks.
Eigen::MatrixXd aligned_descriptor(const Descriptor& d, const std::vector<std::string>& space,
                                   Normalization normalization);

// Computes (or reads from the cache) the descriptor of one mesh.
std::shared_ptr<const Descriptor> cached_descriptor(const Mesh& mesh, const DatabaseOptions& options,
                                                    bool* from_cache = nullptr);

}  // namespace graft::semantic
