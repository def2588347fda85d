// Hostile input through the real executable (docs/INPUT.md): every file, cache, model and script a
// hostile user can hand Graft gets one quick `error: ...` line naming the file (and the element),
// never a hang, a crash, an allocation the file's size does not justify, or library text.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstring>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "app/gui/replay_script.hpp"
#include "core/label/model.hpp"
#include "core/mesh/io.hpp"
#include "core/util/atomic_file.hpp"
#include "core/util/error.hpp"
#include "tests/support/test_support.hpp"

namespace graft {
namespace {

using test::q;
using test::run_graft;

// A closed tetrahedron: 4 vertices, 4 faces.
const char* const kTetra = "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";
const char* const kTetraLabels = "a\n1 2\nb\n3 4\n";

// `graft ARGS` under a 20 s limit (a hang fails the test instead of blocking the suite), timed.
struct Timed {
  test::RunResult r;
  double seconds = 0;
};
Timed run_limited(const std::string& args) {
  const auto t0 = std::chrono::steady_clock::now();
  Timed t;
  t.r = run_graft(args);
  t.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return t;
}

std::string lines_starting_with(const std::string& text, const std::string& prefix) {
  std::istringstream in(text);
  std::string out;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(prefix, 0) == 0) out += line + "\n";
  }
  return out;
}

int count_lines(const std::string& text) {
  int n = 0;
  for (char c : text) n += c == '\n';
  return n;
}

// The contract of CLI.md for bad input: exit 1, exactly one `error:` line that says `what`,
// no library text.
void expect_one_error(const test::RunResult& r, const std::vector<std::string>& what) {
  EXPECT_EQ(r.exit_code, 1) << r.err;
  const std::string errors = lines_starting_with(r.err, "error: ");
  EXPECT_EQ(count_lines(errors), 1) << r.err;
  for (const auto& w : what) EXPECT_NE(errors.find(w), std::string::npos) << "missing '" << w << "' in: " << r.err;
  EXPECT_EQ(r.err.find("std::"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("json.exception"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("basic_filebuf"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("PolyMeshT"), std::string::npos) << r.err;
}

// A binary little-endian PLY of the tetrahedron with one int `label` per face.
std::string binary_ply(const std::vector<std::int32_t>& labels) {
  std::string s =
      "ply\nformat binary_little_endian 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
      "property float z\nelement face 4\nproperty list uchar int vertex_indices\nproperty int "
      "label\nend_header\n";
  const float v[4][3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  s.append(reinterpret_cast<const char*>(v), sizeof v);
  const std::int32_t f[4][3] = {{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}};
  for (int k = 0; k < 4; ++k) {
    s += '\3';
    s.append(reinterpret_cast<const char*>(f[k]), sizeof f[k]);
    s.append(reinterpret_cast<const char*>(&labels[k]), 4);
  }
  return s;
}

TEST(HostileInput, PlyLabelOutOfRangeIsRefusedAtOnce) {
  const auto dir = test::temp_dir("hostile_ply_label");
  test::write_file(dir / "ok.ply", binary_ply({0, 0, 1, 1}));
  const auto ok =
      run_limited("descriptor " + q(dir / "ok.ply") + " --method heat --no-cache --out " + q(dir / "d.csv"));
  ASSERT_EQ(ok.r.exit_code, 0) << ok.r.err;
  test::write_file(dir / "big.ply", binary_ply({0, 2147483647, 1, 1}));
  for (const std::string cmd : {"descriptor", "render"}) {
    const auto t = run_limited(cmd + " " + q(dir / "big.ply") + " --out " +
                               q(dir / ("x." + std::string(cmd == "render" ? "png" : "csv"))));
    expect_one_error(t.r, {"big.ply", "face 1", "out of range"});
    EXPECT_LT(t.seconds, 10.0) << cmd;
  }
}

TEST(HostileInput, OffCountsBeyondTheFileAreTruncation) {
  const auto dir = test::temp_dir("hostile_off_counts");
  for (const std::string count : {"2147483647", "4294967295", "1000000000000"}) {
    test::write_file(dir / "v.off", "OFF\n" + count + " 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
    test::write_file(dir / "f.off", "OFF\n3 " + count + " 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
    for (const char* name : {"v.off", "f.off"}) {
      const auto t = run_limited("descriptor " + q(dir / name) + " --out " + q(dir / "d.csv"));
      expect_one_error(t.r, {name, "truncated", count});
      EXPECT_LT(t.seconds, 10.0) << name << " " << count;
    }
  }
  // An index that only fits after narrowing to int (2^32 + 1 would wrap to 1) is out of range.
  test::write_file(dir / "wrap.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 4294967297 2\n");
  expect_one_error(run_graft("render " + q(dir / "wrap.off") + " --out " + q(dir / "x.png")),
                   {"wrap.off:6", "face 0", "vertex 4294967297"});
}

TEST(HostileInput, FifosAndFoldersAreNotFiles) {
  const auto dir = test::temp_dir("hostile_fifo");
  ASSERT_EQ(::mkfifo((dir / "x.off").c_str(), 0600), 0);
  ASSERT_EQ(::mkfifo((dir / "x_labels.txt").c_str(), 0600), 0);
  fs::create_directories(dir / "folder.off");
  test::write_file(dir / "t.off", kTetra);
  // A blocking open would hang here forever on the FIFO.
  auto t = run_limited("descriptor " + q(dir / "x.off") + " --out " + q(dir / "d.csv"));
  expect_one_error(t.r, {"x.off", "not a regular file"});
  t = run_limited("render " + q(dir / "x.off") + " --out " + q(dir / "x.png"));
  expect_one_error(t.r, {"x.off", "not a regular file"});
  t = run_limited("render " + q(dir / "folder.off") + " --out " + q(dir / "x.png"));
  expect_one_error(t.r, {"folder.off", "is a folder"});
  t = run_limited("descriptor " + q(dir / "t.off") + " --labels " + q(dir / "x_labels.txt") + " --out " +
                  q(dir / "d.csv"));
  expect_one_error(t.r, {"x_labels.txt", "not a regular file"});
  t = run_limited("render " + q(dir / "t.off") + " --selection " + q(dir / "x_labels.txt") + " --out " +
                  q(dir / "x.png"));
  expect_one_error(t.r, {"x_labels.txt", "not a regular file"});
}

TEST(HostileInput, IndexJsonSurvivesABinaryLabelFile) {
  const auto dir = test::temp_dir("hostile_index_utf8");
  test::write_file(dir / "db" / "good.off", kTetra);
  test::write_file(dir / "db" / "good_labels.txt", kTetraLabels);
  test::write_file(dir / "db" / "bad.off", kTetra);
  std::mt19937 rng(21);
  std::string junk;
  for (int k = 0; k < 200; ++k) junk += static_cast<char>(0x80 + rng() % 0x40);  // continuation bytes: never UTF-8
  test::write_file(dir / "db" / "bad_labels.txt", junk);
  const auto r = run_graft("index --db " + q(dir / "db") + " --method heat --no-cache --json " + q(dir / "i.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("warning: skipped " + (dir / "db" / "bad_labels.txt").string() + ":1: label name"),
            std::string::npos)
      << r.err;
  const auto j = nlohmann::json::parse(test::read_file(dir / "i.json"));  // valid UTF-8, or this throws
  EXPECT_EQ(j["broken"], 1);
  EXPECT_EQ(j["labeled"], 1);
  EXPECT_NE(j["meshes"][0]["error"].get<std::string>().find("\\x"), std::string::npos) << j.dump();
  // A file name that is not UTF-8 (Latin-1 here) is escaped in the JSON, not a writer's exception.
  test::write_file(dir / "db" / "caf\xe9.off", kTetra);
  const auto latin = run_graft("index --db " + q(dir / "db") + " --method heat --no-cache --json " + q(dir / "i.json"));
  ASSERT_EQ(latin.exit_code, 0) << latin.err;
  const std::string text = test::read_file(dir / "i.json");
  EXPECT_NE(text.find("caf\\\\xE9.off"), std::string::npos) << text;  // the escape, its backslash doubled by JSON
  // A label name that is not UTF-8 is refused by name, the bytes escaped.
  test::write_file(dir / "n.off", kTetra);
  test::write_file(dir / "n_labels.txt", "a\n1 2\nb\xff\xfe\n3 4\n");
  expect_one_error(run_graft("descriptor " + q(dir / "n.off") + " --no-cache --out " + q(dir / "d.csv")),
                   {"n_labels.txt:3", "b\\xFF\\xFE", "not printable UTF-8"});
}

TEST(HostileInput, ACacheEntryThatIsAFolderIsAMiss) {
  const auto dir = test::temp_dir("hostile_cache_folder");
  test::write_file(dir / "db" / "t.off", kTetra);
  test::write_file(dir / "db" / "t_labels.txt", kTetraLabels);
  const std::string index =
      "index --db " + q(dir / "db") + " --method heat --cache-dir " + q(dir / "cache") + " --json " + q(dir / "i.json");
  ASSERT_EQ(run_graft(index).exit_code, 0);
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir / "cache")) {
    if (e.path().extension() != ".gdsc") continue;
    fs::remove(e.path());
    fs::create_directories(e.path());  // the entry replaced by a folder
    ++entries;
  }
  ASSERT_EQ(entries, 1);
  const auto r = run_graft(index);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(test::read_file(dir / "i.json"));
  EXPECT_EQ(j["labeled"], 1) << j.dump();
  EXPECT_EQ(j["meshes"][0]["from_cache"], false);
  EXPECT_EQ(r.err.find("basic_filebuf"), std::string::npos) << r.err;
}

// The smallest model file load_model accepts: two labels, no stumps, default options.
nlohmann::json tiny_model(const fs::path& dir) {
  label::Model m;
  m.labels = {"a", "b"};
  m.classifiers.resize(2);
  m.compat = Eigen::MatrixXd::Zero(2, 2);
  label::save_model(m, dir / "m.json");
  return nlohmann::json::parse(test::read_file(dir / "m.json"));
}

TEST(HostileInput, EveryModelFieldIsRangeChecked) {
  const auto dir = test::temp_dir("hostile_model");
  test::write_file(dir / "t.off", kTetra);
  const nlohmann::json good = tiny_model(dir);
  ASSERT_NO_THROW(label::load_model(dir / "m.json"));
  struct Case {
    const char* pointer;  // JSON pointer of the field
    nlohmann::json value;
    const char* expected;  // in the message
  };
  const std::vector<Case> cases = {
      {"/features/sdf_rays", 100000000, "features.sdf_rays = 100000000 is out of range"},
      {"/features/geodesic_sources", -1, "features.geodesic_sources = -1 is out of range"},
      {"/features/sdf_cone_degrees", 1e300, "features.sdf_cone_degrees"},
      {"/features/scales/0", -0.5, "features.scales[0]"},
      {"/boost/bins", -1, "boost.bins = -1"},
      {"/boost/rounds", 1e20, "boost.rounds"},
      {"/energy/lambda", -1, "energy.lambda = -1"},
      {"/energy/mu", "x", "energy.mu is \"x\", not a number"},
      {"/feature_names", nlohmann::json::array({"pca@0.025"}), "feature_names"},
      {"/compat/0/1", -3, "compat[0][1]"},
      {"/compat/1/1", 2, "compat[1][1] is not 0"},
      {"/labels/1", "a", "'a' twice"},
      {"/classifiers/0", nlohmann::json::array({nlohmann::json::array({100000, 0, 1, 1})}),
       "classifiers[0][0].feature"},
      {"/classifiers/1", nlohmann::json::array({nlohmann::json::array({0, 1e39, 1, 1})}),
       "classifiers[1][0].threshold"},
  };
  for (const auto& c : cases) {
    nlohmann::json j = good;
    j[nlohmann::json::json_pointer(c.pointer)] = c.value;
    test::write_file(dir / "bad.json", j.dump());
    const auto t = run_limited("label apply --model " + q(dir / "bad.json") + " " + q(dir / "t.off") + " --out " +
                               q(dir / "l.txt"));
    expect_one_error(t.r, {"bad.json", "corrupt labeling model", c.expected});
    EXPECT_LT(t.seconds, 10.0) << c.pointer;
  }
}

// Runs `graft gui --headless --replay SCRIPT` on a one-mesh database.
test::RunResult replay(const fs::path& dir, const std::string& script_arg) {
  test::write_file(dir / "db" / "t.off", kTetra);
  return run_graft("gui --db " + q(dir / "db") + " --headless --no-settings --replay " + script_arg +
                   " --screenshot-dir " + q(dir / "shots"));
}

TEST(HostileInput, ReplayScriptsFailWithOneErrorLine) {
  const auto dir = test::temp_dir("hostile_replay");
  fs::create_directories(dir / "script_folder");
  expect_one_error(replay(dir, q(dir / "script_folder")), {"script_folder", "is a folder"});
  ASSERT_EQ(::mkfifo((dir / "fifo.txt").c_str(), 0600), 0);
  expect_one_error(replay(dir, q(dir / "fifo.txt")), {"fifo.txt", "not a regular file"});
  test::write_file(dir / "s.txt", "open " + (dir / "db" / "t.off").string() +
                                      "\n"
                                      "screenshot ../../escaped\n"
                                      "frames 99999999\n"
                                      "swap 7 10 0.3\n"
                                      "fly away\n"
                                      "screenshot inside\n");
  const auto r = replay(dir, q(dir / "s.txt"));
  expect_one_error(r, {"s.txt:2", "leaves the screenshot folder", "and 3 more failed actions"});
  EXPECT_NE(r.err.find("replay: " + (dir / "s.txt").string() + ":3: `frames`: N 99999999 is out of range"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find(":4: `swap`: ELASTICITY 7 is out of range"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(":5: unknown action `fly`"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir / "escaped.png"));
  EXPECT_FALSE(fs::exists(dir.parent_path() / "escaped.png"));
  EXPECT_TRUE(fs::exists(dir / "shots" / "inside.png"));  // the run went on after the failures
  // A mesh that is a FIFO, opened by the script.
  ASSERT_EQ(::mkfifo((dir / "pipe.off").c_str(), 0600), 0);
  // And a session file whose fields have the wrong types.
  test::write_file(dir / "session.json", "{\"graft_session\": 1, \"history\": [{\"mesh\": 5}]}");
  test::write_file(dir / "p.txt",
                   "open " + (dir / "pipe.off").string() + "\nload_session " + (dir / "session.json").string() + "\n");
  const auto p = replay(dir, q(dir / "p.txt"));
  expect_one_error(p, {"p.txt:1", "pipe.off", "not a regular file", "and 1 more failed actions"});
  EXPECT_NE(p.err.find("p.txt:2: " + (dir / "session.json").string() + ": history[0].mesh is 5, not a string"),
            std::string::npos)
      << p.err;
}

TEST(HostileInput, AReplayScriptMayStartWithAByteOrderMark) {
  const auto dir = test::temp_dir("hostile_replay_bom");
  test::write_file(dir / "s.txt",
                   "\xEF\xBB\xBF"
                   "frames 2\n# a comment\nquit\n");
  const auto lines = gui::read_replay_script(dir / "s.txt");
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0].number, 1);
  EXPECT_EQ(lines[0].text, "frames 2");
  EXPECT_NO_THROW(gui::check_replay_line(lines[0].text));
  EXPECT_EQ(lines[1].text, "quit");
}

TEST(HostileInput, ScreenshotNamesStayInTheirFolder) {
  EXPECT_EQ(gui::screenshot_path("shots", "a"), fs::path("shots/a.png"));
  EXPECT_EQ(gui::screenshot_path("shots", "sub/b.png"), fs::path("shots/sub/b.png"));
  for (const char* bad : {"../x", "a/../../x", "/etc/x", "", "sub/.."}) {
    EXPECT_THROW(gui::screenshot_path("shots", bad), InputError) << bad;
  }
}

TEST(HostileInput, ALabelWithAnEmptyFaceLineHasNoFaces) {
  const auto dir = test::temp_dir("hostile_empty_label");
  test::write_file(dir / "t.off", kTetra);
  test::write_file(dir / "t_labels.txt", "a\n1 2 3 4\nempty\n\nb\n\n");
  const auto r = run_graft("descriptor " + q(dir / "t.off") + " --method heat --no-cache --out " + q(dir / "d.csv"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(test::read_file(dir / "d.csv").substr(0, 2), "a\n");  // the empty labels carry nothing
  // A face line that is not one names its own line.
  test::write_file(dir / "t_labels.txt", "a\n1 2\nb\n3 x\n");
  expect_one_error(run_graft("descriptor " + q(dir / "t.off") + " --no-cache --out " + q(dir / "d.csv")),
                   {"t_labels.txt:4", "'x'"});
}

TEST(HostileInput, OpenMeshKeepsItsMessagesToItself) {
  const auto dir = test::temp_dir("hostile_openmesh");
  // Three faces on one edge: OpenMesh refuses the third with a line of its own on stderr.
  test::write_file(dir / "nm.off", "OFF\n5 3 0\n0 0 0\n1 0 0\n0 1 0\n0 -1 0\n0 0 1\n3 0 1 2\n3 1 0 3\n3 0 1 4\n");
  const auto r = run_graft("render " + q(dir / "nm.off") + " --out " + q(dir / "x.png"));
  expect_one_error(r, {"nm.off", "face 2", "non-manifold"});
  EXPECT_EQ(count_lines(r.err), 1) << r.err;
}

TEST(HostileInput, DatabaseScanSaysWhatItSkips) {
  const auto dir = test::temp_dir("hostile_scan");
  const fs::path db = dir / "db";
  test::write_file(db / "t.off", kTetra);
  test::write_file(db / "t_labels.txt", kTetraLabels);
  fs::create_directories(db / "dir.off");
  fs::create_symlink(db / "nowhere.off", db / "dangling.off");
  fs::create_symlink(db / "loop.off", db / "loop.off");
  ASSERT_EQ(::mkfifo((db / "fifo.off").c_str(), 0600), 0);
  const auto r = run_graft("index --db " + q(db) + " --method heat --no-cache --json " + q(dir / "i.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* name : {"dir.off: is a folder", "dangling.off: a dangling", "loop.off: a dangling or looping",
                           "fifo.off: not a regular file"}) {
    EXPECT_NE(r.err.find(name), std::string::npos) << name << " in " << r.err;
  }
  const auto j = nlohmann::json::parse(test::read_file(dir / "i.json"));
  EXPECT_EQ(j["skipped"].size(), 4u) << j.dump();
  EXPECT_EQ(j["labeled"], 1);
}

// A folder the user cannot read is named with the reason, and the rest of the database is used.
// Root reads any folder, so as root the command runs as `nobody` (setpriv, util-linux), for whom
// the folder's mode 000 holds.
TEST(HostileInput, AnUnreadableFolderIsNamedAndTheRestIndexed) {
  const auto dir = test::temp_dir("hostile_unreadable");
  const fs::path db = dir / "db";
  test::write_file(db / "t.off", kTetra);
  test::write_file(db / "t_labels.txt", kTetraLabels);
  test::write_file(db / "locked" / "u.off", kTetra);
  const fs::path out = dir / "out";
  fs::create_directories(out);
  fs::permissions(out, fs::perms::all);  // writable by `nobody` too
  fs::permissions(db / "locked", fs::perms::none);
  std::string as_user;
  if (::geteuid() == 0) {
    ASSERT_EQ(std::system("setpriv --reuid=65534 --regid=65534 --clear-groups true"), 0)
        << "setpriv cannot switch to the user nobody";
    as_user = "--reuid=65534 --regid=65534 --clear-groups ";
  }
  const std::string cmd = (as_user.empty() ? std::string() : "setpriv " + as_user) + "'" + GRAFT_EXE + "' index --db " +
                          q(db) + " --method heat --no-cache --json " + q(out / "i.json") + " 2>" + q(out / "err.txt");
  const int status = std::system(cmd.c_str());
  fs::permissions(db / "locked", fs::perms::owner_all);  // so that the temp folder can be removed
  ASSERT_TRUE(WIFEXITED(status));
  const std::string err = test::read_file(out / "err.txt");
  ASSERT_EQ(WEXITSTATUS(status), 0) << err;
  EXPECT_NE(err.find((db / "locked").string() + ": cannot read the folder (Permission denied)"), std::string::npos)
      << err;
  const auto j = nlohmann::json::parse(test::read_file(out / "i.json"));
  ASSERT_EQ(j["skipped"].size(), 1u) << j.dump();
  EXPECT_NE(j["skipped"][0].get<std::string>().find("locked: cannot read the folder"), std::string::npos) << j.dump();
  EXPECT_EQ(j["labeled"], 1);
}

TEST(HostileInput, SelectionFilesHoldOneIndexPerLine) {
  const auto dir = test::temp_dir("hostile_selection");
  test::write_file(dir / "t.off", kTetra);
  const std::string render =
      "render " + q(dir / "t.off") + " --width 64 --height 48 --out " + q(dir / "x.png") + " --selection ";
  test::write_file(dir / "bom.txt",
                   "\xEF\xBB\xBF"
                   "1\n2\n");
  EXPECT_EQ(run_graft(render + q(dir / "bom.txt")).exit_code, 0);
  test::write_file(dir / "row.txt", "0\n1 2 3\n");
  expect_one_error(run_graft(render + q(dir / "row.txt")), {"row.txt:2", "one vertex index per line"});
  test::write_file(dir / "empty.txt", "# nothing\n\n");
  expect_one_error(run_graft(render + q(dir / "empty.txt")), {"empty.txt", "the selection is empty"});
}

// A killed writer must leave a mesh and labels that agree. Both are written first and only the
// two renames remain between them (labels first, the mesh last), a window of microseconds that
// at most one of 40 kills may hit; labels written after the mesh's rename would leave the whole
// label write as the window (docs/INPUT.md). The temporaries of killed writers are removed by the
// next write beside them.
TEST(HostileInput, MeshAndLabelsAreSavedAsOneUnit) {
  const auto dir = test::temp_dir("hostile_swap_kill");
  const fs::path out = dir / "x.off";
  auto labeled = [](int subdivisions) {
    const Surface s = test::icosphere(subdivisions);
    Mesh m = Mesh::from_surface(s, "ball");
    Labels l;
    l.names = {"top", "bottom"};
    for (const Tri& t : s.faces) l.face.push_back(s.vertices[t[0]].z() > 0 ? 0 : 1);
    m.set_labels(l);
    return m;
  };
  const Mesh small = labeled(2), big = labeled(4);
  save_mesh_and_labels(small, out);
  int disagree = 0;
  for (int round = 0; round < 40; ++round) {
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      for (;;) {
        save_mesh_and_labels(big, out);
        save_mesh_and_labels(small, out);
      }
    }
    ::usleep(5000 + 1733 * round);
    ::kill(pid, SIGKILL);
    int status = 0;
    ::waitpid(pid, &status, 0);
    try {
      const Mesh back = load_mesh(out);
      EXPECT_TRUE(back.has_labels());
    } catch (const InputError& e) {
      ++disagree;  // a mismatch is always detected (the labels cover other faces), never silent
      EXPECT_NE(std::string(e.what()).find("x_labels.txt"), std::string::npos) << e.what();
    }
  }
  std::printf("[40 kills while saving] %d left a mesh and labels of different saves\n", disagree);
  EXPECT_LE(disagree, 1);
  save_mesh_and_labels(small, out);
  for (const auto& e : fs::directory_iterator(dir)) {
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << e.path();
  }
  // Through the executable: every output goes through the same atomic write, which removes a
  // stale temporary of a dead process beside its target.
  const pid_t dead = fork();
  if (dead == 0) _exit(0);
  ::waitpid(dead, nullptr, 0);
  const fs::path stale = dir / (".d.csv.tmp." + std::to_string(dead) + ".0.1");
  test::write_file(stale, "half a descriptor");
  const auto r = run_graft("descriptor " + q(out) + " --method heat --no-cache --out " + q(dir / "d.csv"));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_FALSE(fs::exists(stale));
}

}  // namespace
}  // namespace graft
