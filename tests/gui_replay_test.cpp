// The desktop application through the real executable: scripted runs rendered headless through
// OSMesa and compared with golden pictures, pixels that must carry the overlay colors, a swap
// undone, a session file that survives SIGKILL while saving, and the real window under Xvfb
// driven by xdotool.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <set>
#include <thread>

#include "app/gui/session.hpp"
#include "core/mesh/io.hpp"
#include "render/image.hpp"
#include "tests/support/golden.hpp"
#include "tests/support/test_support.hpp"

namespace graft {
namespace {

namespace fs = std::filesystem;

render::Image crop(const render::Image& im, int x0, int y0, int w, int h) {
  render::Image out;
  out.width = w;
  out.height = h;
  out.rgba.resize(std::size_t(w) * h * 4);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) std::copy_n(im.pixel(x0 + x, y0 + y), 4, out.pixel(x, y));
  }
  return out;
}

// The selection overlay (255, 64, 32) blended over a shaded label color: clearly red.
bool is_selection_red(const std::uint8_t* p) { return p[0] > 170 && p[0] - p[1] > 90 && p[0] - p[2] > 90; }
// The retrieved overlay (32, 120, 255): clearly blue.
bool is_retrieved_magenta(const std::uint8_t* p) {
  return p[0] > 150 && p[2] > 120 && p[0] - p[1] > 100 && p[2] - p[1] > 70;
}

long count(const render::Image& im, int x0, int x1, bool (*pred)(const std::uint8_t*)) {
  long n = 0;
  for (int y = 0; y < im.height; ++y)
    for (int x = x0; x < x1; ++x) n += pred(im.pixel(x, y)) ? 1 : 0;
  return n;
}

// The 3D view (between the 320-pixel left and 300-pixel right panels, above the status bar).
render::Image view_of(const render::Image& im) { return crop(im, 320, 0, 1280 - 320 - 300, 800 - 26); }

class GuiReplay : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (!test::have_default_db()) return;
    dir_ = new fs::path(test::temp_dir("gui_replay"));
    code_ = test::replay_gui(*dir_,
                             "open biped/biped_00_lo.off\n"
                             "view front\n"
                             "wait_index\n"
                             "screenshot default\n"
                             "stroke 640 220 670 250 0.08\n"
                             "screenshot painted\n"
                             "query\n"
                             "pick_result 0\n"
                             "screenshot results\n"
                             "panels " +
                                 (*dir_ / "panels.json").string() +
                                 "\n"
                                 "save_session " +
                                 (*dir_ / "session.json").string() + "\n",
                             err_);
  }
  void SetUp() override {
    if (!test::have_default_db()) GTEST_SKIP() << "no default database at " << GRAFT_DEFAULT_DB;
    ASSERT_EQ(code_, 0) << err_;
  }
  static render::Image shot(const std::string& name) { return render::read_png(*dir_ / (name + ".png")); }
  static fs::path* dir_;
  static int code_;
  static std::string err_;
};
fs::path* GuiReplay::dir_ = nullptr;
int GuiReplay::code_ = -1;
std::string GuiReplay::err_;

TEST_F(GuiReplay, DefaultDatabaseRendered) {
  const render::Image im = shot("default");
  EXPECT_EQ(im.width, 1280);
  EXPECT_EQ(im.height, 800);
  EXPECT_EQ(test::check_golden(im, "gui_default"), "");
  // The torso (label colors, not the grey background) in the middle of the view.
  const std::uint8_t* p = im.pixel(650, 300);
  EXPECT_GT(int(p[1]) - int(p[2]), 20) << int(p[0]) << "," << int(p[1]) << "," << int(p[2]);
}

TEST_F(GuiReplay, PaintedStrokeShowsTheSelectionWhereItWas) {
  const render::Image im = shot("painted");
  EXPECT_EQ(test::check_golden(im, "gui_painted"), "");
  for (auto [x, y] : {std::pair{640, 220}, {655, 235}, {670, 250}}) {
    const std::uint8_t* p = im.pixel(x, y);
    EXPECT_TRUE(is_selection_red(p)) << x << "," << y << ": " << int(p[0]) << "," << int(p[1]) << "," << int(p[2]);
  }
  EXPECT_EQ(count(shot("default"), 320, 980, is_selection_red), 0);
  EXPECT_GT(count(im, 320, 980, is_selection_red), 800);
}

TEST_F(GuiReplay, ResultsBrowserAndThePickedRegion) {
  const render::Image im = shot("results");
  EXPECT_EQ(test::check_golden(im, "gui_results"), "");
  // The source on the left half keeps its selection; the picked target on the right half shows
  // the retrieved region in blue; the browser (right panel) lists the regions.
  EXPECT_GT(count(im, 320, 650, is_selection_red), 200);
  EXPECT_GT(count(im, 650, 980, is_retrieved_magenta), 1000);
  EXPECT_EQ(count(shot("painted"), 320, 980, is_retrieved_magenta), 0);
  const auto j = nlohmann::json::parse(test::read_file(*dir_ / "session.json"));
  EXPECT_EQ(j["history"].size(), 2u);
  EXPECT_EQ(j["history"][1]["action"], "paint");
  EXPECT_GT(j["selection"].size(), 20u);
}

// The panels' text, which the golden images cannot check (a changed line of text is fewer
// pixels than their tolerance): the status line describes the opened mesh (a replay's `query`
// waits for its results, so the window's "regions retrieved" line never comes), the browser
// lists regions of the database's meshes, each row numbered with its mesh and share, the first
// picked; the history lists the open and the stroke with its selection's size.
TEST_F(GuiReplay, PanelsListTheRegionsAndTheHistory) {
  const auto j = nlohmann::json::parse(test::read_file(*dir_ / "panels.json"));
  const auto& rows = j["results"];
  ASSERT_GE(rows.size(), 2u) << j.dump(1);
  const Mesh opened = load_mesh(fs::path(GRAFT_DEFAULT_DB) / "biped" / "biped_00_lo.off");
  EXPECT_EQ(j["status"], "biped_00_lo.off: " + std::to_string(opened.num_vertices()) + " vertices, " +
                             std::to_string(opened.num_faces()) + " faces, " +
                             std::to_string(opened.label_names().size()) + " labels");
  EXPECT_FALSE(j["status_is_error"].get<bool>());
  EXPECT_TRUE(j["results_error"].is_null());
  EXPECT_EQ(j["picked"], 0);
  std::set<std::string> stems, meshes;
  for (const auto& e : fs::recursive_directory_iterator(GRAFT_DEFAULT_DB))
    if (e.path().extension() == ".off") stems.insert(e.path().stem().string());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    const std::string row = rows[i].get<std::string>();
    char name[128] = "";
    int number = 0, vertices = 0;
    double percent = -1;
    ASSERT_EQ(std::sscanf(row.c_str(), "%d %127s %d v, %lf%% of its mesh", &number, name, &vertices, &percent), 4)
        << row;
    EXPECT_EQ(number, static_cast<int>(i) + 1) << row;
    EXPECT_GT(vertices, 0) << row;
    EXPECT_GT(percent, 0.0) << row;
    EXPECT_LT(percent, 100.0) << row;
    EXPECT_TRUE(stems.count(name)) << row << ": no such mesh in the database";
    meshes.insert(name);
  }
  EXPECT_GE(meshes.size(), 2u) << "the regions come from several meshes";
  const auto session = nlohmann::json::parse(test::read_file(*dir_ / "session.json"));
  EXPECT_EQ(j["history"], (std::vector<std::string>{
                              "1. open (0 v)", "2. paint (" + std::to_string(session["selection"].size()) + " v)"}));
  EXPECT_EQ(j["history_position"], 1);
}

TEST_F(GuiReplay, GoldenComparisonFailsWithoutTheMeshOrTheOverlay) {
  // The tolerance passes a one-pixel shift and fails a missing overlay or mesh.
  const render::Image painted = shot("painted");
  render::Image shifted = painted;
  for (int y = 0; y < painted.height; ++y)
    for (int x = 1; x < painted.width; ++x) std::copy_n(painted.pixel(x - 1, y), 4, shifted.pixel(x, y));
  EXPECT_TRUE(test::images_match(painted, shifted));
  EXPECT_FALSE(test::images_match(painted, shot("default")));  // no overlay
  // The mesh gone: the view filled with the background of its first column.
  const render::Image with_mesh = shot("default");
  render::Image no_mesh = with_mesh;
  for (int y = 0; y < 774; ++y)
    for (int x = 320; x < 980; ++x) std::copy_n(with_mesh.pixel(322, y), 4, no_mesh.pixel(x, y));
  EXPECT_FALSE(test::images_match(with_mesh, no_mesh));
}

// The start of both swap replays: a disk painted on a biped's head, the index ready.
constexpr const char* kPaintedHead =
    "open biped/biped_00_lo.off\n"
    "view front\n"
    "wait_index\n"
    "paint 655 80 0.12\n";

// The swap preview's twist, tilt and scale through the replay verbs: the picture changes with an
// adjustment and comes back when it is undone.
TEST(GuiReplaySwap, AdjustmentsMoveThePreviewAndUndoBringsItBack) {
  if (!test::have_default_db()) GTEST_SKIP() << "no default database";
  const fs::path dir = test::temp_dir("gui_replay_adjust");
  std::string err;
  ASSERT_EQ(test::replay_gui(dir,
                             std::string(kPaintedHead) + "query\n"
                                                         "pick_result 0\n"
                                                         "swap 0.5 10 0.3\n"
                                                         "screenshot plain\n"
                                                         "adjust 0 40 1.5\n"
                                                         "screenshot adjusted\n"
                                                         "undo_adjust\n"
                                                         "screenshot undone\n",
                             err),
            0)
      << err;
  const render::Image plain = render::read_png(dir / "plain.png");
  const render::Image adjusted = render::read_png(dir / "adjusted.png");
  const render::Image undone = render::read_png(dir / "undone.png");
  EXPECT_FALSE(test::images_match(view_of(plain), view_of(adjusted)));
  EXPECT_TRUE(test::images_match(view_of(plain), view_of(undone)))
      << test::compare_images(view_of(plain), view_of(undone)).bad_fraction();
  // Without a preview there is nothing to adjust.
  EXPECT_NE(test::replay_gui(dir, "open biped/biped_00_lo.off\nadjust 10 0 1\n", err), 0);
  EXPECT_NE(err.find("adjust"), std::string::npos) << err;
}

// A model that lacks a label of a swap's result (which has no file yet) is refused with a message
// that names the mesh as the window shows it, not an empty path. The swap is made on a quadruped
// (vertex 99 lies on its head), so its result keeps labels that a biped model lacks, whichever
// head the list puts first.
TEST(GuiReplaySwap, AModelThatDoesNotFitASwapResultIsRefusedByName) {
  if (!test::have_default_db()) GTEST_SKIP() << "no default database";
  const fs::path dir = test::temp_dir("gui_replay_label_swapped");
  const fs::path model = fs::path(GRAFT_SOURCE_DIR) / "fuzz/corpus/model/biped_version1.json";
  std::string err;
  EXPECT_NE(test::replay_gui(dir,
                             "open quadruped/quadruped_00_lo.off\n"
                             "wait_index\n"
                             "paint_vertex 99 0.12\n"
                             "query\n"
                             "pick_result 0\n"
                             "swap 0.5 10 0.3\n"
                             "accept\n"
                             "label " +
                                 model.string() + "\n",
                             err),
            0);
  EXPECT_NE(err.find("the open mesh: the model was trained for other labels"), std::string::npos) << err;
  EXPECT_EQ(err.find(": : "), std::string::npos) << err;
}

TEST(GuiReplaySwap, SwapPreviewAcceptAndUndo) {
  if (!test::have_default_db()) GTEST_SKIP() << "no default database";
  const fs::path dir = test::temp_dir("gui_replay_swap");
  std::string err;
  ASSERT_EQ(test::replay_gui(dir,
                             std::string(kPaintedHead) +
                                 "screenshot before\n"
                                 "query\n"
                                 "pick_result 0\n"
                                 "swap 0.5 10 0.3\n"
                                 "screenshot swap_preview\n"
                                 "accept\n"
                                 "screenshot swapped\n"
                                 "undo\n"
                                 "screenshot undone\n"
                                 "redo\n"
                                 "export " +
                                 (dir / "out.off").string() + "\n",
                             err),
            0)
      << err;
  const render::Image before = render::read_png(dir / "before.png");
  const render::Image preview = render::read_png(dir / "swap_preview.png");
  const render::Image swapped = render::read_png(dir / "swapped.png");
  const render::Image undone = render::read_png(dir / "undone.png");
  EXPECT_EQ(test::check_golden(preview, "gui_swap_preview"), "");
  EXPECT_EQ(test::check_golden(swapped, "gui_swapped"), "");
  // Undo brings back the picture from before the swap (the 3D view; the panels list more history).
  EXPECT_TRUE(test::images_match(view_of(before), view_of(undone)))
      << test::compare_images(view_of(before), view_of(undone)).bad_fraction();
  EXPECT_FALSE(test::images_match(view_of(before), view_of(swapped)));
  // The export is the accepted swap, redone: the vertex count the preview's status line gave,
  // not the source's, every face labeled.
  const std::string preview_line = "graft: swap preview: ";
  const std::size_t at = err.find(preview_line);
  ASSERT_NE(at, std::string::npos) << err;
  const int preview_vertices = std::atoi(err.c_str() + at + preview_line.size());
  const Mesh source = load_mesh(fs::path(GRAFT_DEFAULT_DB) / "biped" / "biped_00_lo.off");
  const Mesh exported = load_mesh(dir / "out.off", {true, std::nullopt, true});
  EXPECT_EQ(exported.num_vertices(), preview_vertices);
  EXPECT_NE(exported.num_vertices(), source.num_vertices());
  for (int f = 0; f < exported.num_faces(); ++f) ASSERT_GE(exported.face_label(f), 0) << "face " << f;
}

// A 3D view that did not change is copied from the frame before instead of drawn again, and so
// are the panels when ImGui draws the same as before (render/picture_cache.hpp): the copy is
// the same picture, and every change shows at once.
TEST(GuiReplayViewCache, AStillViewIsTheSamePictureAndEveryChangeShows) {
  if (!test::have_default_db()) GTEST_SKIP() << "no default database";
  const fs::path dir = test::temp_dir("gui_replay_view_cache");
  std::string err;
  ASSERT_EQ(test::replay_gui(dir,
                             "open biped/biped_00_lo.off\n"
                             "view front\n"
                             "wait_index\n"
                             "screenshot drawn\n"
                             "frames 3\n"
                             "screenshot kept\n"
                             "paint 655 80 0.12\n"
                             "screenshot painted\n"
                             "undo\n"
                             "screenshot undone\n"
                             "heatmap 0\n"
                             "screenshot heat\n"
                             "heatmap -1\n"
                             "view side\n"
                             "screenshot side\n",
                             err),
            0)
      << err;
  const render::Image drawn_frame = render::read_png(dir / "drawn.png");
  const render::Image kept_frame = render::read_png(dir / "kept.png");
  const render::Image painted_frame = render::read_png(dir / "painted.png");
  EXPECT_TRUE(kept_frame.rgba == drawn_frame.rgba);
  // The left panel counts the selected vertices: it is drawn again after the paint.
  EXPECT_FALSE(crop(painted_frame, 0, 0, 320, 774).rgba == crop(drawn_frame, 0, 0, 320, 774).rgba);
  const render::Image drawn = view_of(drawn_frame);
  const render::Image kept = view_of(kept_frame);
  const render::Image painted = view_of(painted_frame);
  const render::Image undone = view_of(render::read_png(dir / "undone.png"));
  const render::Image heat = view_of(render::read_png(dir / "heat.png"));
  const render::Image side = view_of(render::read_png(dir / "side.png"));
  EXPECT_TRUE(kept.rgba == drawn.rgba);
  EXPECT_GT(count(painted, 0, painted.width, is_selection_red), 200);
  EXPECT_EQ(count(drawn, 0, drawn.width, is_selection_red), 0);
  EXPECT_TRUE(undone.rgba == drawn.rgba);
  EXPECT_FALSE(test::images_match(heat, drawn));
  EXPECT_FALSE(test::images_match(side, drawn));
}

TEST(GuiReplayErrors, UnknownActionsAndBadPicksFailTheRunNotTheProcess) {
  if (!test::have_default_db()) GTEST_SKIP() << "no default database";
  const fs::path dir = test::temp_dir("gui_replay_errors");
  std::string err;
  EXPECT_EQ(test::replay_gui(dir, "open nowhere.off\nfly away\npaint 10 10\nswap\nundo\nscreenshot still_alive\n", err),
            1);
  EXPECT_NE(err.find("unknown action `fly`"), std::string::npos) << err;
  EXPECT_TRUE(fs::exists(dir / "still_alive.png"));
}

// Killing the application while it saves its session leaves the old file or the new one.
TEST(GuiSessionFile, SigkillWhileSavingLeavesAParsableFile) {
  if (!test::have_default_db()) GTEST_SKIP() << "no default database";
  const fs::path dir = test::temp_dir("gui_kill_save");
  const fs::path session = dir / "session.json";
  const fs::path db = GRAFT_DEFAULT_DB;
  test::write_file(dir / "script.txt", "open " + (db / "biped" / "biped_00_hi.off").string() +
                                           "\npaint_vertex 10 0.3\npaint_vertex 500 0.3\nsave_session " +
                                           session.string() + " 1000000\n");
  for (int round = 0; round < 4; ++round) {
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      const std::string script = (dir / "script.txt").string();
      const std::string dbs = db.string();
      freopen("/dev/null", "w", stderr);
      execl(GRAFT_EXE, GRAFT_EXE, "gui", "--db", dbs.c_str(), "--headless", "--replay", script.c_str(), (char*)nullptr);
      _exit(127);
    }
    const auto t0 = std::chrono::steady_clock::now();
    while (!fs::exists(session) && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(60)) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50 + 37 * round));
    kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    ASSERT_TRUE(fs::exists(session));
    gui::Session s;
    ASSERT_NO_THROW(s.restore(session)) << "round " << round;
    EXPECT_EQ(s.history().entries().size(), 3u);
    EXPECT_GT(s.selection().size(), 10u);
  }
}

bool have(const char* tool) {
  return std::system((std::string("command -v ") + tool + " >/dev/null 2>&1").c_str()) == 0;
}

// A folder dropped on the window becomes the database (indexed in the background); a dropped
// mesh file is opened; a dropped path that does not exist is an error in the status bar.
TEST(GuiReplayDrop, DroppedFolderBecomesTheDatabase) {
  if (!test::have_default_db()) GTEST_SKIP() << "no default database";
  const fs::path dir = test::temp_dir("gui_replay_drop");
  const fs::path db2 = dir / "other_db";
  fs::create_directories(db2);
  for (const char* stem : {"biped_01_lo", "biped_02_lo"}) {
    for (const char* ext : {".off", "_labels.txt"}) {
      const fs::path from = fs::path(GRAFT_DEFAULT_DB) / "biped" / (std::string(stem) + ext);
      if (fs::exists(from)) fs::copy_file(from, db2 / from.filename());
    }
  }
  std::string err;
  ASSERT_EQ(test::replay_gui(dir,
                             "drop " + db2.string() +
                                 "\n"
                                 "wait_index\n"
                                 "open biped_02_lo.off\n"
                                 "save_session " +
                                 (dir / "s.json").string() +
                                 "\n"
                                 "drop " +
                                 (db2 / "biped_01_lo.off").string() +
                                 "\n"
                                 "save_session " +
                                 (dir / "t.json").string() + "\n",
                             err),
            0)
      << err;
  const auto s = nlohmann::json::parse(test::read_file(dir / "s.json"));
  EXPECT_EQ(fs::path(s["history"][0]["mesh"].get<std::string>()).parent_path(), fs::absolute(db2));
  const auto t = nlohmann::json::parse(test::read_file(dir / "t.json"));
  EXPECT_EQ(fs::path(t["history"].back()["mesh"].get<std::string>()).filename(), "biped_01_lo.off");
  EXPECT_EQ(test::replay_gui(dir, "drop " + (dir / "nothing_here").string() + "\n", err), 1);
  EXPECT_NE(err.find("neither a folder nor a file"), std::string::npos) << err;
}

// The window lists what `graft index` would take and says what it leaves out: a FIFO named like a
// mesh (which must not be dropped without a word) and a dangling link, in the status line and in
// the database panel.
TEST(GuiReplayDrop, AFolderWithAFifoSaysWhatItSkipped) {
  if (!test::have_default_db()) GTEST_SKIP() << "no default database";
  const fs::path dir = test::temp_dir("gui_replay_skipped");
  const fs::path db2 = dir / "db";
  fs::create_directories(db2);
  for (const char* ext : {".off", "_labels.txt"})
    fs::copy_file(fs::path(GRAFT_DEFAULT_DB) / "biped" / (std::string("biped_01_lo") + ext),
                  db2 / (std::string("biped_01_lo") + ext));
  ASSERT_EQ(::mkfifo((db2 / "fifo.off").c_str(), 0600), 0);
  fs::create_symlink(db2 / "nowhere.off", db2 / "dangling.off");
  std::string err;
  ASSERT_EQ(test::replay_gui(dir, "drop " + db2.string() + "\npanels " + (dir / "p.json").string() + "\n", err), 0)
      << err;
  const auto j = nlohmann::json::parse(test::read_file(dir / "p.json"));
  // The status line says it when the folder is read (echoed to stderr; the indexing's own
  // message may have replaced it by the time the panels are written).
  EXPECT_NE(err.find("graft: 1 meshes in " + db2.string() + "; skipped 2: "), std::string::npos) << err;
  EXPECT_FALSE(j["status_is_error"].get<bool>());
  ASSERT_EQ(j["database_skipped"].size(), 2u) << j.dump(1);
  EXPECT_NE(j["database_skipped"][0].get<std::string>().find("dangling.off: a dangling"), std::string::npos)
      << j.dump(1);
  EXPECT_NE(j["database_skipped"][1].get<std::string>().find("fifo.off: not a regular file"), std::string::npos)
      << j.dump(1);
}

// A database nobody labeled: the semantic query has nothing to work with and says so; the
// structural mode (Reeb graphs on both sides) answers on the other meshes, in the same browser.
TEST(GuiReplayStructural, AnUnlabeledDatabaseIsAnsweredByStructure) {
  if (!test::have_default_db()) GTEST_SKIP() << "no default database";
  const fs::path dir = test::temp_dir("gui_replay_structural");
  const fs::path db2 = dir / "bare";
  fs::create_directories(db2);
  for (const char* stem : {"biped_00_lo", "biped_01_lo", "biped_02_lo"})
    fs::copy_file(fs::path(GRAFT_DEFAULT_DB) / "biped" / (std::string(stem) + ".off"),
                  db2 / (std::string(stem) + ".off"));
  const std::string start = "drop " + db2.string() + "\nwait_index\nopen " + (db2 / "biped_00_lo.off").string() +
                            "\nview front\nstroke 640 220 670 250 0.08\n";
  std::string err;
  EXPECT_EQ(test::replay_gui(dir, start + "query\n", err), 1) << err;
  EXPECT_NE(err.find("no labels"), std::string::npos) << err;
  ASSERT_EQ(test::replay_gui(
                dir, start + "structural on\nquery\npick_result 0\npanels " + (dir / "p.json").string() + "\n", err),
            0)
      << err;
  const auto j = nlohmann::json::parse(test::read_file(dir / "p.json"));
  EXPECT_TRUE(j["results_error"].is_null()) << j.dump(1);
  std::set<std::string> meshes;
  for (const auto& row : j["results"]) {
    char name[128] = "";
    int number = 0, vertices = 0;
    double percent = -1;
    const std::string text = row.get<std::string>();
    ASSERT_EQ(std::sscanf(text.c_str(), "%d %127s %d v, %lf%% of its mesh", &number, name, &vertices, &percent), 4)
        << text;
    EXPECT_GT(vertices, 0) << text;
    EXPECT_LT(percent, 100.0) << text;
    EXPECT_NE(std::string(name), "biped_00_lo") << "the painted mesh answers itself";
    meshes.insert(name);
  }
  EXPECT_EQ(meshes, (std::set<std::string>{"biped_01_lo", "biped_02_lo"})) << j.dump(1);
  EXPECT_EQ(test::replay_gui(dir, "structural maybe\n", err), 1);
  EXPECT_NE(err.find("not on or off"), std::string::npos) << err;
}

// Learned labels in the application: an unlabeled biped of a small database is labeled from the
// database's labeled bipeds (in the background, as the Label button does), the labels are
// corrected with the brush, and the correction is undone; every state exported and compared.
TEST(GuiReplayLabel, LearnedLabelsThenBrushCorrectionAndUndo) {
  if (!test::have_default_db()) GTEST_SKIP() << "no default database";
  const fs::path dir = test::temp_dir("gui_replay_label");
  const fs::path db = dir / "db";
  fs::create_directories(db / "biped");
  const fs::path src = fs::path(GRAFT_DEFAULT_DB) / "biped";
  for (const char* stem : {"biped_00_lo", "biped_01_lo", "biped_02_lo"}) {
    for (const char* ext : {".off", "_labels.txt"})
      fs::copy_file(src / (std::string(stem) + ext), db / "biped" / (std::string(stem) + ext));
  }
  fs::copy_file(src / "biped_05_lo.off", db / "biped" / "biped_05_lo.off");  // its labels stay out
  std::string err;
  ASSERT_EQ(test::replay_gui(dir,
                             "drop " + db.string() +
                                 "\n"
                                 "wait_index\n"
                                 "open " +
                                 (db / "biped" / "biped_05_lo.off").string() +
                                 "\n"
                                 "label\n"
                                 "export " +
                                 (dir / "labeled.off").string() +
                                 "\n"
                                 "view front\n"
                                 "paint 640 300 0.15\n"
                                 "relabel head\n"
                                 "export " +
                                 (dir / "relabeled.off").string() +
                                 "\n"
                                 "undo\n"
                                 "undo\n"
                                 "export " +
                                 (dir / "undone.off").string() + "\n",
                             err),
            0)
      << err;
  EXPECT_NE(err.find("labeled "), std::string::npos) << err;
  const Mesh truth = load_mesh(src / "biped_05_lo.off");
  const Mesh labeled = load_mesh(dir / "labeled.off");
  const Mesh relabeled = load_mesh(dir / "relabeled.off");
  const Mesh undone = load_mesh(dir / "undone.off");
  ASSERT_TRUE(labeled.has_labels());
  ASSERT_EQ(labeled.num_faces(), truth.num_faces());
  // The learned labels: most faces as the generator labeled them.
  int right = 0;
  for (int f = 0; f < truth.num_faces(); ++f) {
    right +=
        label_key(truth.label_names()[truth.face_label(f)]) == label_key(labeled.label_names()[labeled.face_label(f)]);
  }
  const double accuracy = double(right) / truth.num_faces();
  std::printf("learned labels in the GUI: %.3f of %d faces right\n", accuracy, truth.num_faces());
  EXPECT_GT(accuracy, 0.85);
  // The correction: some faces became head, no face changed to anything else.
  const int head = relabeled.labels().find("head");
  ASSERT_NE(head, Labels::kNone);
  int to_head = 0, other = 0;
  for (int f = 0; f < truth.num_faces(); ++f) {
    const std::string before = labeled.label_names()[labeled.face_label(f)];
    const std::string after = relabeled.label_names()[relabeled.face_label(f)];
    if (before == after) continue;
    (relabeled.face_label(f) == head ? to_head : other) += 1;
  }
  EXPECT_GT(to_head, 20);
  EXPECT_EQ(other, 0);
  // Undo (of the relabel and the paint) is back at the learned labels.
  EXPECT_EQ(undone.labels().face, labeled.labels().face);
}

// The real window under Xvfb, driven by xdotool: a click paints a dab on the chest (the query
// then splits the view, the source on the left), a drag paints a stroke down the torso, ctrl+z
// undoes the drag, ctrl+q quits; the saved session shows it. Keys reach the app through GLFW's
// key callback queue (ImGui 1.86 alone drops a press and release within one frame).
TEST(GuiXvfb, ClickDragAndKeyThroughXdotool) {
  if (!have("xvfb-run") || !have("xdotool")) GTEST_SKIP() << "needs xvfb-run and xdotool";
  if (!test::have_default_db()) GTEST_SKIP() << "no default database";
  const fs::path dir = test::temp_dir("gui_xdotool");
  const fs::path session = dir / "session.json";
  const fs::path db = GRAFT_DEFAULT_DB;
  // Pixel positions for the 1280x800 window and the default camera on biped_00_lo: the chest
  // at (720, 260) in the whole view, the torso at x = 525-530 in the split view.
  const std::string drive = "timeout 300 '" + std::string(GRAFT_EXE) + "' gui --db '" + db.string() + "' --mesh '" +
                            (db / "biped" / "biped_00_lo.off").string() + "' --save-session '" + session.string() +
                            "' 2>'" + (dir / "app.log").string() +
                            "' & app=$!\n"
                            // Waits (at most 180 s) for a line of the app's status log: indexing and querying run in
                            // the background and take longer on a loaded machine or under sanitizers.
                            "wait_for() { for i in $(seq 1800); do grep -q \"$1\" '" +
                            (dir / "app.log").string() +
                            "' && return 0; sleep 0.1; done; return 1; }\n"
                            "w=$(xdotool search --sync --name '^Graft$' | head -1)\n"
                            "wait_for 'database indexed' || exit 3\n"
                            "sleep 0.5\n"
                            "xdotool windowfocus --sync $w\n"
                            "xdotool mousemove --window $w 720 260 sleep 0.5 click 1\n"
                            "wait_for 'regions retrieved' || exit 4\n"
                            "sleep 0.5\n"
                            "xdotool mousemove --window $w 525 300 sleep 0.5 mousedown 1 sleep 0.3\n"
                            "for y in 310 320 330 340 350; do xdotool mousemove --window $w 530 $y sleep 0.1; done\n"
                            "xdotool sleep 0.3 mouseup 1 sleep 1 key ctrl+z sleep 0.5 key ctrl+q\n"
                            "wait $app\n";
  test::write_file(dir / "drive.sh", drive);
  const std::string cmd = "xvfb-run -a -n " + std::to_string(100 + ::getpid() % 800) +
                          " -s '-screen 0 1280x800x24' sh '" + (dir / "drive.sh").string() + "' >'" +
                          (dir / "out.txt").string() + "' 2>&1";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
      << "exit " << WEXITSTATUS(status) << "\n"
      << test::read_file(dir / "out.txt") << test::read_file(dir / "app.log");
  ASSERT_TRUE(fs::exists(session)) << test::read_file(dir / "out.txt");
  const auto j = nlohmann::json::parse(test::read_file(session));
  ASSERT_EQ(j["history"].size(), 3u) << j.dump(1).substr(0, 400);
  EXPECT_EQ(j["history"][1]["action"], "paint");  // the click
  EXPECT_EQ(j["history"][2]["action"], "paint");  // the drag
  EXPECT_EQ(j["history_position"], 1);            // ctrl+z
  EXPECT_GT(j["history"][2]["selection"].size(), j["history"][1]["selection"].size());
}

// Settings persist between runs of the real window: the first run (1000x700, the brush grown
// twice with `]`, quit with ctrl+q) writes them; the second, given neither --size nor keys,
// starts from them and writes them back unchanged.
TEST(GuiXvfb, SettingsPersistBetweenRuns) {
  if (!have("xvfb-run") || !have("xdotool")) GTEST_SKIP() << "needs xvfb-run and xdotool";
  if (!test::have_default_db()) GTEST_SKIP() << "no default database";
  const fs::path dir = test::temp_dir("gui_settings_runs");
  const fs::path config = dir / "config";
  const fs::path db = GRAFT_DEFAULT_DB;
  const std::string app = "GRAFT_CONFIG_DIR='" + config.string() + "' timeout 300 '" + std::string(GRAFT_EXE) +
                          "' gui --db '" + db.string() + "' --mesh '" + (db / "biped" / "biped_00_lo.off").string() +
                          "'";
  const std::string drive = app + " --size 1000 --height 700 2>'" + (dir / "app1.log").string() +
                            "' & pid=$!\n"
                            "w=$(xdotool search --sync --name '^Graft$' | head -1)\n"
                            "sleep 1\n"
                            "xdotool windowfocus --sync $w\n"
                            "xdotool key bracketright sleep 0.3 key bracketright sleep 0.3 key ctrl+q\n"
                            "wait $pid || exit 3\n"
                            "cp '" +
                            (config / "settings.json").string() + "' '" + (dir / "first.json").string() +
                            "' || exit 4\n" + app + " --quit-after-frames 5 2>'" + (dir / "app2.log").string() +
                            "' || exit 5\n";
  test::write_file(dir / "drive.sh", drive);
  const std::string cmd = "xvfb-run -a -n " + std::to_string(100 + (::getpid() + 400) % 800) +
                          " -s '-screen 0 1280x800x24' sh '" + (dir / "drive.sh").string() + "' >'" +
                          (dir / "out.txt").string() + "' 2>&1";
  const int status = std::system(cmd.c_str());
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0)
      << "exit " << WEXITSTATUS(status) << "\n"
      << test::read_file(dir / "out.txt") << test::read_file(dir / "app1.log");
  const auto first = nlohmann::json::parse(test::read_file(dir / "first.json"));
  EXPECT_EQ(first["window"]["width"], 1000);
  EXPECT_EQ(first["window"]["height"], 700);
  EXPECT_NEAR(first["brush_fraction"].get<double>(), 0.04 * 1.15 * 1.15, 1e-9);
  EXPECT_EQ(fs::path(first["database"].get<std::string>()), fs::absolute(db).lexically_normal());
  const auto second = nlohmann::json::parse(test::read_file(config / "settings.json"));
  EXPECT_EQ(second["window"]["width"], 1000);  // no --size: the remembered size
  EXPECT_EQ(second["window"]["height"], 700);
  EXPECT_NEAR(second["brush_fraction"].get<double>(), first["brush_fraction"].get<double>(), 1e-9);
}

}  // namespace
}  // namespace graft
