// `graft gui` through the real executable: under Xvfb with a scripted quit, and without a
// display (a clear error, exit 1). Skips cleanly when xvfb-run is not installed.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdlib>
#include <sstream>

#include "render/image.hpp"
#include "tests/support/test_support.hpp"

namespace graft {
namespace {

namespace fs = std::filesystem;

bool have_xvfb() { return std::system("command -v xvfb-run >/dev/null 2>&1") == 0; }

// Runs a shell command line, capturing stderr into the returned string; sets exit_code.
std::string run_shell(const std::string& command, int& exit_code, const fs::path& dir) {
  const fs::path err = dir / "stderr.txt";
  const int status = std::system((command + " 2>'" + err.string() + "' >/dev/null").c_str());
  exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return test::read_file(err);
}

void write_db(const fs::path& dir) {
  const Surface s = test::icosphere(3);
  std::ostringstream off;
  off << "OFF\n" << s.num_vertices() << " " << s.num_faces() << " 0\n";
  for (const Vec3& v : s.vertices) off << v.x() << " " << v.y() << " " << v.z() << "\n";
  for (const Tri& f : s.faces) off << "3 " << f[0] << " " << f[1] << " " << f[2] << "\n";
  fs::create_directories(dir / "spheres");
  test::write_file(dir / "spheres" / "ball.off", off.str());
  test::write_file(dir / "broken.off", "OFF\n3 1 0\n0 0 0\n");
}

// -a picks a free display; starting the search at a number of this process's own keeps
// parallel test processes from racing for the same one.
std::string xvfb() {
  return "xvfb-run -a -n " + std::to_string(100 + ::getpid() % 800) + " -s '-screen 0 1280x800x24' ";
}

TEST(CliGui, RunsUnderXvfbAndQuitsWhenScripted) {
  if (!have_xvfb()) GTEST_SKIP() << "xvfb-run is not installed (apt-get install xvfb xauth)";
  const fs::path dir = test::temp_dir("cli_gui_xvfb");
  write_db(dir / "db");
  const fs::path shot = dir / "gui.png";
  int code = -1;
  const std::string err = run_shell(xvfb() + "'" + GRAFT_EXE + "' gui --db '" + (dir / "db").string() + "' --mesh '" +
                                        (dir / "db" / "spheres" / "ball.off").string() +
                                        "' --quit-after-frames 10 --screenshot '" + shot.string() + "'",
                                    code, dir);
  ASSERT_EQ(code, 0) << err;
  ASSERT_TRUE(fs::exists(shot));
  const render::Image image = render::read_png(shot);
  EXPECT_EQ(image.width, 1280);
  EXPECT_EQ(image.height, 800);
  // The center of the 3D view (right of the 320-pixel panel) shows the clay sphere: warmer
  // than the neutral grey background.
  const std::uint8_t* center = image.pixel(320 + (1280 - 320) / 2, 390);
  EXPECT_GT(int(center[0]) - int(center[2]), 8) << int(center[0]) << "," << int(center[1]) << "," << int(center[2]);
}

TEST(CliGui, ABadMeshIsAStatusNotACrash) {
  if (!have_xvfb()) GTEST_SKIP() << "xvfb-run is not installed (apt-get install xvfb xauth)";
  const fs::path dir = test::temp_dir("cli_gui_bad");
  write_db(dir / "db");
  int code = -1;
  const std::string err = run_shell(xvfb() + "'" + GRAFT_EXE + "' gui --db '" + (dir / "nowhere").string() +
                                        "' --mesh '" + (dir / "db" / "broken.off").string() + "' --quit-after-frames 3",
                                    code, dir);
  EXPECT_EQ(code, 0) << err;
  // Both failures are in the status bar (echoed to stderr), naming what failed, and the window
  // ran on.
  EXPECT_NE(err.find("graft: error: cannot show " + (dir / "db" / "broken.off").string()), std::string::npos) << err;
  EXPECT_NE(err.find("graft: error: "), err.rfind("graft: error: ")) << "two errors expected: " << err;
  EXPECT_NE(err.find((dir / "nowhere").string()), std::string::npos) << err;
}

TEST(CliGui, NoSubcommandOpensTheGui) {
  if (!have_xvfb()) GTEST_SKIP() << "xvfb-run is not installed (apt-get install xvfb xauth)";
  const fs::path dir = test::temp_dir("cli_gui_default");
  write_db(dir / "db");
  int code = -1;
  // A settings folder of its own: the window reopens the database it last had, so one that an
  // earlier test in this process remembered would win over GRAFT_DEFAULT_DB.
  const std::string err =
      run_shell("GRAFT_GUI_QUIT_AFTER_FRAMES=3 GRAFT_CONFIG_DIR='" + (dir / "config").string() +
                    "' GRAFT_DEFAULT_DB='" + (dir / "db").string() + "' " + xvfb() + "'" + GRAFT_EXE + "'",
                code, dir);
  EXPECT_EQ(code, 0) << err;
  // It is the window, on the default database GRAFT_DEFAULT_DB names (its scan in the status
  // bar), not the help or another subcommand.
  EXPECT_NE(err.find(" meshes in " + (dir / "db").string()), std::string::npos) << err;
}

TEST(CliGui, WithoutADisplayItFailsClearly) {
  const fs::path dir = test::temp_dir("cli_gui_nodisplay");
  int code = -1;
  const std::string err = run_shell(
      std::string("env -u DISPLAY -u WAYLAND_DISPLAY '") + GRAFT_EXE + "' gui --quit-after-frames 1", code, dir);
  EXPECT_EQ(code, 1);
  EXPECT_NE(err.find("error: cannot open a window (no display)"), std::string::npos) << err;
}

}  // namespace
}  // namespace graft
