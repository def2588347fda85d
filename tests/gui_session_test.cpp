// The GUI's session without any UI: brush strokes, undo/redo, swap-free history, save/restore.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <sstream>

#include "app/gui/session.hpp"
#include "app/gui/settings.hpp"
#include "core/mesh/io.hpp"
#include "core/mesh/mesh.hpp"
#include "core/util/error.hpp"
#include "tests/support/test_support.hpp"

namespace graft {
namespace {

namespace fs = std::filesystem;

fs::path write_ball(const fs::path& dir) {
  const Surface s = test::icosphere(3);
  std::ostringstream off;
  off << "OFF\n" << s.num_vertices() << " " << s.num_faces() << " 0\n";
  for (const Vec3& v : s.vertices) off << v.x() << " " << v.y() << " " << v.z() << "\n";
  for (const Tri& f : s.faces) off << "3 " << f[0] << " " << f[1] << " " << f[2] << "\n";
  test::write_file(dir / "ball.off", off.str());
  return dir / "ball.off";
}

TEST(GuiHistory, UndoRedoAndANewEditDropsTheFuture) {
  gui::History h;
  EXPECT_FALSE(h.can_undo());
  h.push({"open", nullptr, "a", {}});
  h.push({"paint", nullptr, "a", {1, 2}});
  h.push({"paint", nullptr, "a", {1, 2, 3}});
  EXPECT_TRUE(h.undo());
  EXPECT_TRUE(h.undo());
  EXPECT_FALSE(h.undo());
  EXPECT_TRUE(h.redo());
  EXPECT_EQ(h.current().selection, (std::vector<int>{1, 2}));
  h.push({"erase", nullptr, "a", {2}});
  EXPECT_FALSE(h.can_redo());
  EXPECT_EQ(h.entries().size(), 3u);
  EXPECT_EQ(h.current().action, "erase");
}

// The window redraws the mesh's overlay when Session::revision() moves (it once compared the
// selection's size and ends, and missed changes in between), so every change of what it shows
// must move it: each dab of a running stroke, its end, an erase, undo, redo, a jump in the
// history, a restore.
TEST(GuiSession, EveryChangeOfTheSceneMovesTheRevision) {
  const fs::path dir = test::temp_dir("gui_session_revision");
  gui::Session s;
  std::uint64_t last = s.revision();
  auto moved = [&] {
    const bool m = s.revision() != last;
    last = s.revision();
    return m;
  };
  s.open(write_ball(dir));
  EXPECT_TRUE(moved());
  s.begin_stroke(false);
  EXPECT_TRUE(moved());
  s.dab({0, Vec3(1.0 / 3, 1.0 / 3, 1.0 / 3)}, 0.3);
  EXPECT_TRUE(moved());
  s.dab({40, Vec3(1.0 / 3, 1.0 / 3, 1.0 / 3)}, 0.3);
  EXPECT_TRUE(moved());
  s.end_stroke();
  EXPECT_TRUE(moved());
  const std::vector<int> painted = s.selection();
  ASSERT_GT(painted.size(), 4u);
  s.paint({0, Vec3(1, 0, 0)}, 0.15, /*erase=*/true);
  EXPECT_NE(s.selection(), painted);
  EXPECT_TRUE(moved());
  EXPECT_TRUE(s.undo());
  EXPECT_TRUE(moved());
  EXPECT_EQ(s.selection(), painted);
  EXPECT_TRUE(s.redo());
  EXPECT_TRUE(moved());
  s.goto_history(1);
  EXPECT_TRUE(moved());
  s.clear_selection();
  EXPECT_TRUE(moved());
  const fs::path file = dir / "session.json";
  s.save(file);
  EXPECT_FALSE(moved());  // saving changes nothing shown
  s.restore(file);
  EXPECT_TRUE(moved());
  const std::uint64_t answer = s.answer_revision();
  s.cancel_swap();  // no preview: nothing to cancel
  EXPECT_EQ(s.answer_revision(), answer);
}

TEST(GuiSession, StrokesUndoRedoAndRestore) {
  const fs::path dir = test::temp_dir("gui_session");
  const fs::path mesh = write_ball(dir);
  gui::Session s;
  s.open(mesh);
  ASSERT_TRUE(s.has_mesh());
  EXPECT_TRUE(s.selection().empty());

  // One stroke of two dabs is one history entry.
  s.begin_stroke(false);
  s.dab({0, Vec3(1.0 / 3, 1.0 / 3, 1.0 / 3)}, 0.3);
  s.dab({5, Vec3(1.0 / 3, 1.0 / 3, 1.0 / 3)}, 0.3);
  EXPECT_FALSE(s.live_selection().empty());
  EXPECT_TRUE(s.selection().empty());  // not committed until the stroke ends
  s.end_stroke();
  const std::vector<int> painted = s.selection();
  ASSERT_FALSE(painted.empty());
  EXPECT_EQ(s.history().entries().size(), 2u);

  s.paint({0, Vec3(1, 0, 0)}, 0.15, /*erase=*/true);
  EXPECT_LT(s.selection().size(), painted.size());
  s.clear_selection();
  EXPECT_TRUE(s.selection().empty());
  EXPECT_EQ(s.history().entries().size(), 4u);

  EXPECT_TRUE(s.undo());
  EXPECT_TRUE(s.undo());
  EXPECT_EQ(s.selection(), painted);
  EXPECT_TRUE(s.redo());
  EXPECT_TRUE(s.undo());

  const fs::path file = dir / "session.json";
  s.save(file);
  gui::Session r;
  r.restore(file);
  EXPECT_EQ(r.selection(), painted);
  EXPECT_EQ(r.history().position(), 1);
  EXPECT_EQ(r.history().entries().size(), 4u);
  EXPECT_TRUE(r.redo());
  EXPECT_EQ(r.history().current().action, "erase");

  // Export with labels is atomic and loadable.
  r.export_mesh(dir / "out.off");
  EXPECT_EQ(load_mesh(dir / "out.off").num_vertices(), s.mesh().num_vertices());
}

TEST(GuiSession, ErrorsAreInputErrors) {
  const fs::path dir = test::temp_dir("gui_session_errors");
  gui::Session s;
  EXPECT_THROW(s.open(dir / "missing.off"), InputError);
  EXPECT_THROW(s.start_query(), InputError);
  test::write_file(dir / "bad.json", "{ not json");
  EXPECT_THROW(s.restore(dir / "bad.json"), InputError);
  EXPECT_THROW(s.accept_swap(), InputError);
  s.open(write_ball(dir));
  EXPECT_THROW(s.start_query(), InputError);  // nothing painted
  s.paint({0, Vec3(1, 0, 0)}, 0.3);
  EXPECT_THROW(s.start_query(), InputError);  // no database yet
}

// A session file's numbers are range-checked, each error naming the file and the field, and a
// refused file leaves the open session as it was.
TEST(GuiSession, SessionFileNumbersAreRangeChecked) {
  const fs::path dir = test::temp_dir("gui_session_ranges");
  const fs::path ball = write_ball(dir);
  gui::Session s;
  s.open(ball);
  s.paint({0, Vec3(1, 0, 0)}, 0.3);
  const std::vector<int> painted = s.selection();
  ASSERT_FALSE(painted.empty());
  s.save(dir / "good.json");
  const std::string good = test::read_file(dir / "good.json");
  const std::string radius = "\"brush_radius\": " + nlohmann::json(s.brush_radius).dump();
  ASSERT_NE(good.find(radius), std::string::npos) << good;
  ASSERT_NE(good.find("\"history_position\": 1"), std::string::npos) << good;
  auto with = [&](const std::string& from, const std::string& to) {
    std::string text = good;
    const auto at = text.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) text.replace(at, from.size(), to);
    return text;
  };
  const std::string first_vertex = "\"selection\": [\n    " + std::to_string(painted.front());
  const std::vector<std::pair<std::string, std::string>> bad = {
      {with("\"history_position\": 1", "\"history_position\": 1e20"), "history_position"},
      {with("\"history_position\": 1", "\"history_position\": -1"), "history_position"},
      {with("\"history_position\": 1", "\"history_position\": 0.5"), "history_position"},
      {with(radius, "\"brush_radius\": 1e300"), "brush_radius"},
      {with(radius, "\"brush_radius\": -0.1"), "brush_radius"},
      {with(radius, "\"brush_radius\": \"big\""), "brush_radius"},
      {with("\"graft_session\": 1", "\"graft_session\": 2"), "graft_session"},
      {with(first_vertex, "\"selection\": [\n    1e20"), "history[1].selection"},
      {with(first_vertex, "\"selection\": [\n    -3"), "history[1].selection"},
      {with(first_vertex, "\"selection\": [\n    2.5"), "history[1].selection"},
  };
  for (std::size_t i = 0; i < bad.size(); ++i) {
    const fs::path file = dir / ("bad" + std::to_string(i) + ".json");
    test::write_file(file, bad[i].first);
    try {
      s.restore(file);
      ADD_FAILURE() << "accepted " << bad[i].second << " in " << bad[i].first;
    } catch (const InputError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(file.string()), std::string::npos) << what;
      EXPECT_NE(what.find(bad[i].second), std::string::npos) << what;
    }
    EXPECT_EQ(s.selection(), painted) << "a refused file changed the session";
  }
  gui::Session r;
  r.restore(dir / "good.json");
  EXPECT_EQ(r.selection(), painted);
  EXPECT_DOUBLE_EQ(r.brush_radius, s.brush_radius);
}

}  // namespace
}  // namespace graft

namespace graft {
namespace {

TEST(GuiSettings, RoundTripMissingAndBrokenFiles) {
  const fs::path dir = test::temp_dir("gui_settings");
  const fs::path path = dir / "sub" / "settings.json";
  std::string warning;
  gui::Settings d = gui::load_settings(path, &warning);  // missing: the defaults, no warning
  EXPECT_TRUE(warning.empty());
  EXPECT_EQ(d.window_width, 1280);
  gui::Settings s;
  s.database = "/some/where";
  s.window_x = 12;
  s.window_y = 34;
  s.window_width = 1000;
  s.window_height = 700;
  s.brush_fraction = 0.07;
  s.up_axis = 2;
  s.flat = true;
  s.wireframe = true;
  s.labels = false;
  s.elasticity = 0.25;
  s.iterations = 7;
  s.overlap = 0.5;
  gui::save_settings(path, s);  // makes the folder
  const gui::Settings r = gui::load_settings(path, &warning);
  EXPECT_TRUE(warning.empty());
  EXPECT_EQ(r.database, s.database);
  EXPECT_EQ(r.window_x, 12);
  EXPECT_EQ(r.window_y, 34);
  EXPECT_EQ(r.window_width, 1000);
  EXPECT_EQ(r.window_height, 700);
  EXPECT_DOUBLE_EQ(r.brush_fraction, 0.07);
  EXPECT_EQ(r.up_axis, 2);
  EXPECT_TRUE(r.flat);
  EXPECT_TRUE(r.wireframe);
  EXPECT_FALSE(r.labels);
  EXPECT_DOUBLE_EQ(r.elasticity, 0.25);
  EXPECT_EQ(r.iterations, 7);
  EXPECT_DOUBLE_EQ(r.overlap, 0.5);
  // A broken file: the defaults and a warning naming it; the file itself is left alone.
  test::write_file(path, "{\"window\": {\"width\": 10");
  const gui::Settings b = gui::load_settings(path, &warning);
  EXPECT_NE(warning.find(path.string()), std::string::npos) << warning;
  EXPECT_EQ(b.window_width, 1280);
  EXPECT_EQ(test::read_file(path), "{\"window\": {\"width\": 10");
  // Out-of-range values are clamped, wrong types fall back to the defaults.
  test::write_file(path, "{\"brush_fraction\": 50, \"up_axis\": 9, \"iterations\": \"many\"}");
  warning.clear();
  const gui::Settings c = gui::load_settings(path, &warning);
  EXPECT_FALSE(warning.empty());  // "many" is not a number: the whole file is ignored, with a warning
  EXPECT_DOUBLE_EQ(c.brush_fraction, 0.04);
  test::write_file(path, "{\"brush_fraction\": 50, \"up_axis\": 9}");
  const gui::Settings e = gui::load_settings(path);
  EXPECT_DOUBLE_EQ(e.brush_fraction, 1.0);
  EXPECT_EQ(e.up_axis, 2);
  // The swap iterations: the slider's range (0 skips the soft ICP), beyond it clamped.
  test::write_file(path, "{\"iterations\": 80}");
  EXPECT_EQ(gui::load_settings(path).iterations, gui::kMaxSwapIterations);
  test::write_file(path, "{\"iterations\": 0}");
  EXPECT_EQ(gui::load_settings(path).iterations, 0);
}

// The swap runs on a worker: start_swap returns at once, the preview arrives by polling; a
// result that arrives after the selection changed is dropped with a message, never applied.
TEST(GuiSession, SwapRunsInTheBackgroundAndAStaleResultIsDropped) {
  const fs::path db = GRAFT_DEFAULT_DB;
  if (!fs::exists(db / "biped" / "biped_00_lo.off")) GTEST_SKIP() << "no default database";
  gui::Session s;
  semantic::DatabaseOptions options;
  options.method = geodesic::Method::Heat;
  s.database().start(db, options);
  s.database().wait();
  ASSERT_TRUE(s.database().ready());
  s.open(db / "biped" / "biped_00_lo.off");
  // A dab on the top of the head (largest y).
  const Mesh& m = s.mesh();
  int top = 0;
  const TriMesh& tri = m.tri();
  for (int v = 0; v < m.num_vertices(); ++v) {
    if (tri.point(TriMesh::VertexHandle(v))[1] > tri.point(TriMesh::VertexHandle(top))[1]) top = v;
  }
  int face = -1;
  for (auto fh : tri.vf_range(TriMesh::VertexHandle(top))) face = fh.idx();
  ASSERT_GE(face, 0);
  s.paint({face, Vec3(1.0 / 3, 1.0 / 3, 1.0 / 3)}, 0.1 * s.diagonal(), false);
  ASSERT_FALSE(s.selection().empty());
  s.start_query();
  s.wait_query();
  ASSERT_TRUE(s.results() && !s.results()->hits.empty());
  ASSERT_EQ(s.picked(), 0);

  gui::SwapParams params;
  s.start_swap(params);
  EXPECT_THROW(s.start_swap(params), InputError);  // one at a time
  s.wait_swap();
  EXPECT_FALSE(s.swap_running());
  ASSERT_TRUE(s.swap_error().empty()) << s.swap_error();
  ASSERT_TRUE(s.swap_preview());
  EXPECT_GT(s.swap_preview()->mesh.num_vertices(), 0);
  s.cancel_swap();

  // The preview's correction reaches the swap: a 1.2 scale scales the new part's alignment.
  gui::SwapParams bigger = params;
  bigger.scale = 1.2;
  s.compute_swap(params);
  const double plain = s.swap_preview()->report.alignments.at(0).transform.scale;
  s.compute_swap(bigger);
  EXPECT_NEAR(s.swap_preview()->report.alignments.at(0).transform.scale / plain, 1.2, 1e-9);
  bigger.scale = 0.0;
  EXPECT_THROW(s.start_swap(bigger), InputError);
  s.cancel_swap();

  // Paint again while the swap runs: its result belongs to the old selection.
  s.start_swap(params);
  s.paint({face, Vec3(1.0 / 3, 1.0 / 3, 1.0 / 3)}, 0.2 * s.diagonal(), false);
  s.wait_swap();
  EXPECT_FALSE(s.swap_preview());
  EXPECT_NE(s.swap_error().find("changed"), std::string::npos) << s.swap_error();
}

}  // namespace
}  // namespace graft
