#include "app/gui/database_scan.hpp"

#include <algorithm>
#include <system_error>

#include "core/mesh/io.hpp"
#include "core/semantic/database.hpp"
#include "core/util/text.hpp"

namespace graft::gui {

namespace fs = std::filesystem;

// The list is the same walk as the database's own (semantic::Database::scan), so the window shows
// the meshes that `graft index` and the indexing would take, and says what it skipped.
DatabaseScan scan_database(const fs::path& folder, std::size_t max_entries) {
  DatabaseScan scan;
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    scan.error = "database folder " + folder.string() + " does not exist or is not a folder";
    return scan;
  }
  std::vector<fs::path> files;
  try {
    files = semantic::Database::scan(folder, &scan.skipped);
  } catch (const std::exception& e) {
    scan.error = e.what();
    return scan;
  }
  // Shown in the window and in panel JSON: file names that are not UTF-8 are escaped.
  for (std::string& why : scan.skipped) why = escape_text(why);
  for (const fs::path& file : files) {
    DatabaseEntry entry;
    entry.path = file;
    entry.display_name = fs::relative(file, folder, ec).generic_string();
    if (entry.display_name.empty()) entry.display_name = file.filename().string();
    try {
      entry.labeled = find_label_file(file).has_value();
    } catch (const std::exception&) {
      entry.labeled = false;
    }
    scan.entries.push_back(std::move(entry));
    if (scan.entries.size() >= max_entries) {
      scan.error = "only the first " + std::to_string(max_entries) + " meshes of " + folder.string() + " are listed";
      break;
    }
  }
  std::sort(scan.entries.begin(), scan.entries.end(),
            [](const DatabaseEntry& a, const DatabaseEntry& b) { return a.display_name < b.display_name; });
  return scan;
}

}  // namespace graft::gui
