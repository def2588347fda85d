#pragma once
// Atomic saves: a crash or a full disk leaves either the old file or the new one, never a
// broken one. Content goes to a temporary file in the same folder, is flushed to disk, and then
// renamed over the destination (rename is atomic within one file system).
#include <filesystem>
#include <functional>
#include <ostream>
#include <string>

namespace graft {

// Calls write(stream) on a temporary file beside `path`, then renames it to `path`.
// Throws InputError naming the path if the folder is not writable or the write fails;
// on failure the temporary file is removed and `path` is untouched.
void write_file_atomically(const std::filesystem::path& path,
                           const std::function<void(std::ostream&)>& write, bool binary = false);

// Convenience for text that is already in memory.
void write_text_atomically(const std::filesystem::path& path, const std::string& text);

}  // namespace graft
