// The structural mode in the window, through the real executable (headless replays): the Reeb
// graph drawn over the open mesh and over the picked result's, the painted region's nodes and
// their matches lit, and "Label from this mesh" with its undo.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/wait.h>

#include <cstdlib>

#include "core/mesh/io.hpp"
#include "core/structure/match.hpp"
#include "render/image.hpp"
#include "tests/support/golden.hpp"
#include "tests/support/test_support.hpp"

namespace graft {
namespace {

namespace fs = std::filesystem;

// The drawn graph's colors, unshaded (ImGui draws them flat over the mesh): a plain node's white
// fill, and the yellow of the painted region's nodes and of their matches.
bool is_node_white(const std::uint8_t* p) { return p[0] > 246 && p[1] > 246 && p[2] > 246; }
bool is_node_yellow(const std::uint8_t* p) { return p[0] > 235 && p[1] > 205 && p[1] < 240 && p[2] < 40; }

struct PixelCount {
  long n = 0;
  double x = 0, y = 0;  // their mean position
};

PixelCount count_in(const render::Image& im, int x0, int x1, bool (*pred)(const std::uint8_t*)) {
  PixelCount c;
  for (int y = 0; y < im.height - 26; ++y)  // above the status bar
    for (int x = x0; x < x1; ++x)
      if (pred(im.pixel(x, y))) {
        ++c.n;
        c.x += x;
        c.y += y;
      }
  if (c.n > 0) {
    c.x /= double(c.n);
    c.y /= double(c.n);
  }
  return c;
}

// The 3D view runs from x = 320 to 980 (between the panels); split, the target is from 650.
TEST(GuiStructure, TheReebGraphIsDrawnOverTheMeshAndThePaintedNodesAreLit) {
  if (!test::have_default_db()) GTEST_SKIP() << "no default database";
  const fs::path dir = test::temp_dir("gui_structure_graph");
  std::string err;
  ASSERT_EQ(test::replay_gui(dir,
                             "open biped/biped_00_lo.off\n"
                             "view front\n"
                             "wait_index\n"
                             "screenshot plain\n"
                             "graph on\n"
                             "screenshot graph\n"
                             "stroke 640 220 670 250 0.08\n"
                             "screenshot graph_painted\n"
                             "structural on\n"
                             "query\n"
                             "pick_result 0\n"
                             "screenshot graph_matched\n"
                             "graph off\n"
                             "screenshot graph_off\n",
                             err),
            0)
      << err;
  const auto shot = [&](const char* name) { return render::read_png(dir / (std::string(name) + ".png")); };
  const render::Image plain = shot("plain"), graph = shot("graph"), painted = shot("graph_painted"),
                      matched = shot("graph_matched"), off = shot("graph_off");
  EXPECT_EQ(test::check_golden(painted, "gui_structure_graph_painted"), "");
  EXPECT_EQ(test::check_golden(matched, "gui_structure_graph_matched"), "");
  // The nodes: white disks over the mesh, none before the graph is on or after it is off.
  EXPECT_EQ(count_in(plain, 320, 980, is_node_white).n, 0);
  EXPECT_GT(count_in(graph, 320, 980, is_node_white).n, 300);
  EXPECT_EQ(count_in(graph, 320, 980, is_node_yellow).n, 0) << "nothing painted yet";
  EXPECT_EQ(count_in(off, 320, 980, is_node_white).n, 0);
  EXPECT_EQ(count_in(off, 320, 980, is_node_yellow).n, 0);
  // Painted on the chest, (640, 220)-(670, 250): the node lit is the body's, whose patch holds the
  // chest (its disk on the body's midline, between the shoulders' node at y = 175 and the legs'
  // at 435), not a limb's.
  const PixelCount lit = count_in(painted, 320, 980, is_node_yellow);
  EXPECT_GT(lit.n, 60);
  EXPECT_NEAR(lit.x, 684, 15) << lit.y;
  EXPECT_GT(lit.y, 200) << lit.x;
  EXPECT_LT(lit.y, 400) << lit.x;
  // Matched: the source keeps its lit node on the left half; the picked biped on the right half
  // has its matched nodes lit as well, over its own graph.
  EXPECT_GT(count_in(matched, 320, 650, is_node_yellow).n, 30);
  EXPECT_GT(count_in(matched, 650, 980, is_node_yellow).n, 30);
  EXPECT_GT(count_in(matched, 650, 980, is_node_white).n, 100);
  // `graph` takes on or off, and needs a mesh.
  EXPECT_EQ(test::replay_gui(dir, "graph sideways\n", err), 1);
  EXPECT_NE(err.find("is not on or off"), std::string::npos) << err;
  EXPECT_EQ(test::replay_gui(dir, "graph on\n", err), 1);
  EXPECT_NE(err.find("no mesh is open"), std::string::npos) << err;
}

// An unlabeled biped labeled from a labeled one of the database through the structural match,
// then undone; the errors first (nothing picked; a picked mesh without labels).
TEST(GuiStructure, LabelFromThisMeshCarriesTheLabelsOverAndUndoes) {
  if (!test::have_default_db()) GTEST_SKIP() << "no default database";
  const fs::path dir = test::temp_dir("gui_structure_label_from");
  const fs::path src = fs::path(GRAFT_DEFAULT_DB) / "biped", db = dir / "db";
  fs::create_directories(db);
  fs::copy_file(src / "biped_00_lo.off", db / "biped_00_lo.off");  // its labels stay out
  for (const char* ext : {".off", "_labels.txt"})
    fs::copy_file(src / (std::string("biped_01_lo") + ext), db / (std::string("biped_01_lo") + ext));
  fs::copy_file(src / "biped_02_lo.off", db / "biped_02_lo.off");  // unlabeled too
  const std::string start = "drop " + db.string() + "\nwait_index\nopen " + (db / "biped_00_lo.off").string() +
                            "\nview front\nstroke 640 220 670 250 0.08\nstructural on\n";
  std::string err;
  EXPECT_EQ(test::replay_gui(dir, start + "label_from\n", err), 1);
  EXPECT_NE(err.find("pick a retrieved region first"), std::string::npos) << err;
  // The answers on the two others, each a row; biped_02's rows name a mesh without labels.
  ASSERT_EQ(test::replay_gui(dir, start + "query\npanels " + (dir / "p.json").string() + "\n", err), 0) << err;
  const auto j = nlohmann::json::parse(test::read_file(dir / "p.json"));
  int labeled_row = -1, bare_row = -1;
  for (std::size_t i = 0; i < j["results"].size(); ++i) {
    const std::string row = j["results"][i].get<std::string>();
    if (row.find("biped_01_lo") != std::string::npos && labeled_row < 0) labeled_row = int(i);
    if (row.find("biped_02_lo") != std::string::npos && bare_row < 0) bare_row = int(i);
  }
  ASSERT_GE(labeled_row, 0) << j.dump(1);
  ASSERT_GE(bare_row, 0) << j.dump(1);
  EXPECT_EQ(test::replay_gui(dir, start + "query\npick_result " + std::to_string(bare_row) + "\nlabel_from\n", err), 1);
  EXPECT_NE(err.find("biped_02_lo.off has no labels to give"), std::string::npos) << err;
  ASSERT_EQ(test::replay_gui(dir,
                             start + "query\npick_result " + std::to_string(labeled_row) +
                                 "\n"
                                 "label_from\n"
                                 "export " +
                                 (dir / "labeled.off").string() +
                                 "\n"
                                 "panels " +
                                 (dir / "after.json").string() +
                                 "\n"
                                 "undo\n"
                                 "export " +
                                 (dir / "undone.off").string() + "\n",
                             err),
            0)
      << err;
  const auto after = nlohmann::json::parse(test::read_file(dir / "after.json"));
  EXPECT_NE(after["status"].get<std::string>().find("from biped_01_lo.off by structure"), std::string::npos)
      << after.dump(1);
  EXPECT_EQ(after["history"].back().get<std::string>().rfind(std::to_string(after["history"].size()) + ". label", 0),
            0u)
      << after.dump(1);
  const Mesh truth = load_mesh(src / "biped_00_lo.off");
  const Mesh labeled = load_mesh(dir / "labeled.off");
  ASSERT_TRUE(labeled.has_labels());
  ASSERT_EQ(labeled.num_faces(), truth.num_faces());
  // Exactly what `graft match --transfer-labels` gives for the pair (the same matching).
  const auto cli = test::run_graft("match --source " + test::q(db / "biped_00_lo.off") + " --target " +
                                   test::q(db / "biped_01_lo.off") + " --json " + test::q(dir / "m.json") +
                                   " --transfer-labels " + test::q(dir / "cli_labels.txt"));
  ASSERT_EQ(cli.exit_code, 0) << cli.err;
  EXPECT_EQ(test::read_file(dir / "labeled_labels.txt"), test::read_file(dir / "cli_labels.txt"));
  // biped_01's names, more than half the area right (0.62 when written; the largest label, the
  // torso, holds about a third of the faces).
  const double right = structure::labeled_area_share(truth, labeled.labels(), truth.labels());
  std::printf("label from this mesh (biped_00 from biped_01): %.3f of the area right\n", right);
  EXPECT_GT(right, 0.5);
  // Undo: back to the unlabeled mesh.
  EXPECT_FALSE(load_mesh(dir / "undone.off").has_labels());
}

}  // namespace
}  // namespace graft
