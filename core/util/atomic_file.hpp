#pragma once
// Atomic saves: a crash or a full disk leaves either the old file or the new one, never a
// broken one. Content goes to a temporary file in the same folder, is flushed to disk, and then
// renamed over the destination (rename is atomic within one file system).
#include <filesystem>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

namespace graft {

// Calls write(stream) on a temporary file beside `path`, then renames it to `path`.
// Throws InputError naming the path if the folder is not writable or the write fails;
// on failure the temporary file is removed and `path` is untouched.
void write_file_atomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write,
                           bool binary = false);

// Convenience for text that is already in memory.
void write_text_atomically(const std::filesystem::path& path, const std::string& text);

// One file of a write_files_atomically batch.
struct AtomicWrite {
  std::filesystem::path path;
  std::function<void(std::ostream&)> write;
  bool binary = false;
};

// Files that belong together (a mesh and its labels): every temporary is written and flushed
// first, then they are renamed in the order given, so that a kill leaves at most the short gap
// between two renames, never a half-written set. Put the file readers look for last (the mesh),
// so that it only appears once the others are in place. On failure nothing is renamed.
void write_files_atomically(const std::vector<AtomicWrite>& files);

// Removes the temporaries a killed writer left beside `path` (`.NAME.tmp.PID.*` of processes
// that no longer run). Called by every atomic write.
void remove_stale_temporaries(const std::filesystem::path& path);

}  // namespace graft
