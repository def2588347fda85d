#pragma once
// Reeb graphs kept on disk, as the semantic descriptors are (core/semantic/cache.hpp): a graph
// with its descriptors costs 0.1-0.6 s for a PSB mesh, and every structural command and query
// needs one per mesh. Entries are keyed by the mesh's content (positions and faces; never its
// file name or date, and not its labels, which the graph never reads) and by every option the
// graph depends on; they are versioned, checksummed and written atomically, in the descriptor
// cache's folder (semantic::default_cache_dir) as KEY.greeb. An entry that is corrupt, of
// another version or of another mesh is ignored, recomputed and written again.
#include <cstdint>
#include <filesystem>
#include <optional>

#include "core/structure/reeb_graph.hpp"

namespace graft::structure {

namespace fs = std::filesystem;

// Bumped whenever the record's layout or the graph's computation changes.
inline constexpr std::uint32_t kGraphCacheVersion = 1;

// FNV-1a of the version, the options, the positions and the faces.
std::uint64_t graph_key(const Mesh& mesh, const ReebOptions& options);

class GraphDiskCache {
 public:
  explicit GraphDiskCache(fs::path dir = {});  // empty: semantic::default_cache_dir()

  // The stored graph of `mesh`, or nothing when absent, corrupt, of another version, of another
  // key, or not a valid graph of a mesh of this size (each said in the log).
  std::optional<ReebGraph> load(std::uint64_t key, const Mesh& mesh) const;
  // Atomically; a failure to write (a read-only folder) is logged, not thrown.
  void store(std::uint64_t key, const ReebGraph& graph) const;
  fs::path file_for(std::uint64_t key) const;
  const fs::path& dir() const { return dir_; }

 private:
  fs::path dir_;
};

struct GraphCacheUse {
  bool use = true;  // false: neither read nor write
  fs::path dir;     // empty: semantic::default_cache_dir()
};

// The graph from the cache when a valid entry is there (`from_cache` set), else built and stored.
ReebGraph cached_reeb_graph(const Mesh& mesh, const ReebOptions& options, const GraphCacheUse& cache = {},
                            bool* from_cache = nullptr);

}  // namespace graft::structure
