#pragma once
// The descriptor cache: descriptors are expensive (one geodesic solve per label), so they are
// kept on disk, keyed by the content of the mesh and its labels (never by file name or date,
// so a changed file is never served a stale descriptor). Files are versioned, checksummed and
// written atomically; a corrupt or outdated file is ignored and recomputed. The cache lives
// in the user's cache folder, never in the database folder, unless asked.
#include <cstdint>
#include <filesystem>
#include <optional>

#include "core/semantic/descriptor.hpp"

namespace graft::semantic {

namespace fs = std::filesystem;

// Bumped whenever the file layout or the descriptor's computation changes.
inline constexpr std::uint32_t kCacheFormatVersion = 1;

// A 64-bit FNV-1a hash of positions, faces, label names and face labels, plus the method and
// the format version.
std::uint64_t descriptor_key(const Mesh& mesh, geodesic::Method method);

// $GRAFT_CACHE_DIR, else $XDG_CACHE_HOME/graft/descriptors, else ~/.cache/graft/descriptors.
fs::path default_cache_dir();

class DescriptorCache {
 public:
  explicit DescriptorCache(fs::path dir = default_cache_dir());

  // The cached descriptor, or nothing if absent, corrupt, of another version or another key.
  std::optional<Descriptor> load(std::uint64_t key, int num_vertices) const;
  // Stores atomically; a failure to write (read-only folder) is logged, not thrown.
  void store(std::uint64_t key, const Descriptor& descriptor) const;
  fs::path file_for(std::uint64_t key) const;
  const fs::path& dir() const { return dir_; }

 private:
  fs::path dir_;
};

}  // namespace graft::semantic
