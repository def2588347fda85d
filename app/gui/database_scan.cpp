#include "app/gui/database_scan.hpp"

#include <algorithm>
#include <system_error>

#include "core/mesh/io.hpp"

namespace graft::gui {

namespace fs = std::filesystem;

DatabaseScan scan_database(const fs::path& folder, std::size_t max_entries) {
  DatabaseScan scan;
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    scan.error = "database folder " + folder.string() + " does not exist or is not a folder";
    return scan;
  }
  fs::recursive_directory_iterator it(folder, fs::directory_options::skip_permission_denied, ec);
  for (; !ec && it != fs::recursive_directory_iterator(); it.increment(ec)) {
    if (!it->is_regular_file(ec) || !is_mesh_file(it->path())) continue;
    DatabaseEntry entry;
    entry.path = it->path();
    entry.display_name = fs::relative(it->path(), folder, ec).generic_string();
    if (entry.display_name.empty()) entry.display_name = it->path().filename().string();
    try {
      entry.labeled = find_label_file(it->path()).has_value();
    } catch (const std::exception&) {
      entry.labeled = false;
    }
    scan.entries.push_back(std::move(entry));
    if (scan.entries.size() >= max_entries) {
      scan.error = "only the first " + std::to_string(max_entries) + " meshes of " + folder.string() + " are listed";
      break;
    }
  }
  if (ec) scan.error = "cannot read " + folder.string() + ": " + ec.message();
  std::sort(scan.entries.begin(), scan.entries.end(),
            [](const DatabaseEntry& a, const DatabaseEntry& b) { return a.display_name < b.display_name; });
  return scan;
}

}  // namespace graft::gui
