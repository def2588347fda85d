#pragma once
// Reading a whole input file safely. A path given to Graft may name a folder, a FIFO (whose
// open blocks until a writer comes), a device or a socket; these are refused with a clear
// message before any read, so that no command can hang or read endlessly on them.
#include <filesystem>
#include <string>

namespace graft {

// The content of the regular file `path`. Throws InputError "PATH: no such file", "PATH: is a
// folder, not a file", "PATH: not a regular file (a FIFO, device or socket)" or "PATH: cannot
// read (reason)". Symbolic links are followed.
std::string read_regular_file(const std::filesystem::path& path);

// What read_regular_file would refuse `path` for, or "" when it is a readable regular file
// (checked without opening it, so that a FIFO is never opened).
std::string why_not_a_regular_file(const std::filesystem::path& path);

}  // namespace graft
