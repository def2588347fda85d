#pragma once
// The meshes of a database folder, found recursively, for the GUI's list.
#include <filesystem>
#include <string>
#include <vector>

namespace graft::gui {

struct DatabaseEntry {
  std::filesystem::path path;  // the mesh file
  std::string display_name;    // path relative to the folder, '/'-separated
  bool labeled = false;        // a label file sits next to it (PLY labels are found on load)
};

struct DatabaseScan {
  std::vector<DatabaseEntry> entries;  // sorted by display_name
  std::string error;                   // why the folder could not be read (empty = fine)
  std::vector<std::string> skipped;    // "PATH: why" for each file or folder left out, sorted
};

// Never throws: an unreadable or missing folder comes back as `error`.
DatabaseScan scan_database(const std::filesystem::path& folder, std::size_t max_entries = 20000);

}  // namespace graft::gui
