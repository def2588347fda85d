// The window while its database is being indexed, through the real executable (headless replay on
// the generated default database, 16 meshes): a mesh is on screen before any mesh is indexed,
// a query answers over the meshes ready so far and says so, and the answers over the whole
// database come once it is indexed. The replay holds the indexing where the script says
// (`wait_index N`), so what each screenshot shows does not depend on the worker's speed.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <set>
#include <string>

#include "render/image.hpp"
#include "tests/support/test_support.hpp"

namespace graft {
namespace {

namespace fs = std::filesystem;

// Pixels of the 3D view (between the 320-pixel left and 300-pixel right panels, above the status
// bar) that are clearly colored: the label colors of a mesh, not the grey background.
long indexing_colored_view_pixels(const render::Image& im) {
  long n = 0;
  for (int y = 0; y < 774; ++y) {
    for (int x = 320; x < 980; ++x) {
      const std::uint8_t* p = im.pixel(x, y);
      const int hi = std::max({p[0], p[1], p[2]}), lo = std::min({p[0], p[1], p[2]});
      if (hi - lo > 40) ++n;
    }
  }
  return n;
}

// The mesh names of the panels' result rows ("  1  biped_01_lo\n    57 v, ...").
std::set<std::string> indexing_result_meshes(const nlohmann::json& panels) {
  std::set<std::string> names;
  for (const auto& row : panels["results"]) {
    char name[128] = "";
    int number = 0;
    if (std::sscanf(row.get<std::string>().c_str(), "%d %127s", &number, name) == 2) names.insert(name);
  }
  return names;
}

TEST(GuiIndexing, AMeshAtOnceAndAnswersOverTheMeshesReadySoFar) {
  if (!test::have_default_db()) GTEST_SKIP() << "no default database at " << GRAFT_DEFAULT_DB;
  const fs::path dir = test::temp_dir("gui_indexing");
  const std::string panels = "panels " + (dir / "p").string();
  std::string err;
  ASSERT_EQ(test::replay_gui(dir,
                             "open biped/biped_00_lo.off\n"
                             "panels " +
                                 (dir / "p0.json").string() +
                                 "\n"
                                 "screenshot start\n"
                                 "wait_index 4\n"
                                 "view front\n"
                                 "stroke 640 220 670 250 0.08\n"
                                 "query\n" +
                                 panels +
                                 "1.json\n"
                                 "screenshot partial\n"
                                 "wait_index\n"
                                 "query\n" +
                                 panels +
                                 "2.json\n"
                                 "screenshot complete\n",
                             err),
            0)
      << err;

  // Before anything is indexed, a mesh opens and is drawn.
  const auto p0 = nlohmann::json::parse(test::read_file(dir / "p0.json"));
  EXPECT_EQ(p0["index"]["meshes"], 0) << p0.dump(1);
  EXPECT_FALSE(p0["index"]["complete"].get<bool>());
  ASSERT_EQ(p0["history"].size(), 1u);
  EXPECT_GT(indexing_colored_view_pixels(render::read_png(dir / "start.png")), 5000);

  // Held at 4 meshes (the folder's first four: biped_00_hi, 00_lo, 01_lo, 02_lo): the answers
  // come from those alone, and the results say over how many.
  const auto p1 = nlohmann::json::parse(test::read_file(dir / "p1.json"));
  EXPECT_EQ(p1["index"]["meshes"], 4) << p1.dump(1);
  EXPECT_EQ(p1["answers_over"], "answers over 4 of 16 meshes, indexing...");
  EXPECT_TRUE(p1["results_error"].is_null()) << p1.dump(1);
  const std::set<std::string> partial = indexing_result_meshes(p1);
  ASSERT_FALSE(partial.empty()) << p1.dump(1);
  for (const std::string& name : partial) {
    EXPECT_TRUE(name == "biped_00_hi" || name == "biped_01_lo" || name == "biped_02_lo") << name;
  }

  // Indexed: no note, and the meshes beyond the first four answer too.
  const auto p2 = nlohmann::json::parse(test::read_file(dir / "p2.json"));
  EXPECT_EQ(p2["index"]["meshes"], 16) << p2.dump(1);
  EXPECT_TRUE(p2["index"]["complete"].get<bool>());
  EXPECT_EQ(p2["answers_over"], "");
  const std::set<std::string> all = indexing_result_meshes(p2);
  EXPECT_GT(all.size(), partial.size()) << p2.dump(1);
  EXPECT_TRUE(all.count("biped_05_lo") || all.count("biped_04_lo") || all.count("biped_03_lo")) << p2.dump(1);
}

// The real window (under Xvfb), given a database and no mesh: its first labeled mesh is on screen
// in the first frames, while the indexing has only begun.
TEST(GuiIndexing, TheWindowShowsTheFirstLabeledMeshAtOnce) {
  if (std::system("command -v xvfb-run >/dev/null 2>&1") != 0) GTEST_SKIP() << "needs xvfb-run";
  if (!test::have_default_db()) GTEST_SKIP() << "no default database at " << GRAFT_DEFAULT_DB;
  const fs::path dir = test::temp_dir("gui_indexing_window");
  const fs::path shot = dir / "first.png";
  const std::string cmd = "xvfb-run -a -n " + std::to_string(100 + ::getpid() % 800) + " -s '-screen 0 1280x800x24' '" +
                          GRAFT_EXE + "' gui --no-settings --db '" + std::string(GRAFT_DEFAULT_DB) +
                          "' --quit-after-frames 3 --screenshot '" + shot.string() + "' 2>'" +
                          (dir / "err.txt").string() + "' >/dev/null";
  const int status = std::system(cmd.c_str());
  const std::string err = test::read_file(dir / "err.txt");
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << err;
  EXPECT_NE(err.find("16 meshes in " + std::string(GRAFT_DEFAULT_DB) + "; showing biped_00_hi.off"), std::string::npos)
      << err;
  EXPECT_GT(indexing_colored_view_pixels(render::read_png(shot)), 5000);
}

}  // namespace
}  // namespace graft
