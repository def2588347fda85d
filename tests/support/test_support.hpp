#pragma once
// Shared helpers for tests: temporary folders, small meshes, the shared data folder, and
// running the real `graft` executable.
#include <filesystem>
#include <memory>
#include <string>
#include <utility>

#include "core/mesh/mesh.hpp"
#include "core/select/query.hpp"
#include "core/semantic/database.hpp"

namespace graft::test {

namespace fs = std::filesystem;

// A fresh, empty folder under the system temp dir, unique to this test process and name.
fs::path temp_dir(const std::string& name);

void write_file(const fs::path& path, const std::string& text);
std::string read_file(const fs::path& path);

// The PSB folder of ../shared, or empty when it is absent (tests then GTEST_SKIP()); with
// GRAFT_REQUIRE_SHARED=1 (CI) its absence is also a test failure.
fs::path psb_dir();

// A closed octahedron (6 vertices, 8 faces) and a UV-free icosphere of `subdivisions` levels.
Surface octahedron();
Surface icosphere(int subdivisions, double radius = 1.0);
// 1-to-4 midpoint subdivision: the same surface with more vertices; original vertices keep their
// indices, and `face_parent` (if given) receives the original face of each new face.
Surface midpoint_subdivide(const Surface& s, std::vector<int>* face_parent = nullptr);

// A lopsided labeled creature ("tip", "head", "body" by height; a thin head on a fat body) whose
// parts intrinsic features can tell apart; `variant` seeds its proportions.
std::pair<Surface, Labels> lopsided_creature(int variant, int subdivisions = 3);

// Runs `graft <args>` (the build's executable), capturing stdout and stderr.
struct RunResult {
  int exit_code = -1;
  std::string out;
  std::string err;
};
RunResult run_graft(const std::string& args);
// `graft gui --headless --replay SCRIPT` (the script's text, written into `dir`) run from the default
// database's parent, so that the database field reads the same whatever the checkout; screenshots
// go into `dir`. The exit code; stderr in `err`.
int replay_gui(const fs::path& dir, const std::string& script, std::string& err);
// The generated default database is there (GRAFT_DEFAULT_DB).
bool have_default_db();
// `path` in single quotes, for the command lines given to run_graft.
std::string q(const fs::path& path);

// Two meshes indexed together (heat descriptors, no cache), so that their descriptors share one
// label space: da() is a's, db_() is b's.
struct IndexedPair {
  semantic::Database db;
  std::unique_ptr<select::QueryIndex> index;
  const Eigen::MatrixXd& da() const { return index->descriptor(0); }
  const Eigen::MatrixXd& db_() const { return index->descriptor(1); }
};
std::unique_ptr<IndexedPair> index_pair(const Mesh& a, const Mesh& b);

}  // namespace graft::test
