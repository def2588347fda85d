// The real `graft render` on files the test writes: a picture with mesh pixels, labels and a
// selection drawn, and `error:` + exit 1 for bad input.
#include <gtest/gtest.h>

#include <cstdlib>
#include <sstream>

#include "render/image.hpp"
#include "tests/support/golden.hpp"
#include "tests/support/test_support.hpp"

namespace graft {
namespace {

namespace fs = std::filesystem;

// An OFF file of the icosphere, with two labels (upper / lower half) in PSB form.
fs::path write_ball_off(const fs::path& dir, bool labels) {
  const Surface s = test::icosphere(3);
  std::ostringstream off;
  off << "OFF\n" << s.num_vertices() << " " << s.num_faces() << " 0\n";
  for (const Vec3& v : s.vertices) off << v.x() << " " << v.y() << " " << v.z() << "\n";
  for (const Tri& f : s.faces) off << "3 " << f[0] << " " << f[1] << " " << f[2] << "\n";
  const fs::path mesh = dir / "ball.off";
  test::write_file(mesh, off.str());
  if (labels) {
    std::ostringstream top, bottom;
    for (int f = 0; f < s.num_faces(); ++f) {
      const double y = (s.vertices[s.faces[f][0]] + s.vertices[s.faces[f][1]] + s.vertices[s.faces[f][2]]).y();
      (y > 0 ? top : bottom) << (f + 1) << " ";
    }
    test::write_file(dir / "ball_labels.txt", "top\n" + top.str() + "\nbottom\n" + bottom.str() + "\n");
  }
  return mesh;
}

long count_pixels(const render::Image& image, bool (*predicate)(const std::uint8_t*)) {
  long n = 0;
  for (int y = 0; y < image.height; ++y)
    for (int x = 0; x < image.width; ++x) n += predicate(image.pixel(x, y)) ? 1 : 0;
  return n;
}

bool is_background(const std::uint8_t* p) {
  // The light grey gradient: nearly neutral and bright.
  return std::abs(int(p[0]) - int(p[2])) < 16 && p[0] > 185;
}
bool is_selection(const std::uint8_t* p) { return p[0] > 200 && p[1] < 140 && p[2] < 110; }

TEST(CliRender, WritesAPictureWithMeshPixels) {
  const fs::path dir = test::temp_dir("cli_render_plain");
  const fs::path mesh = write_ball_off(dir, /*labels=*/true);
  const fs::path out = dir / "ball.png";
  const auto r = test::run_graft("render '" + mesh.string() + "' --width 200 --height 150 --view front --out '" +
                                 out.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_TRUE(fs::exists(out));
  const render::Image image = render::read_png(out);
  EXPECT_EQ(image.width, 200);
  EXPECT_EQ(image.height, 150);
  EXPECT_TRUE(is_background(image.pixel(0, 0)));
  const long mesh_pixels = static_cast<long>(image.width) * image.height - count_pixels(image, is_background);
  EXPECT_GT(mesh_pixels, 200 * 150 / 4) << "the sphere should fill a good part of the picture";
  // Two labels: the upper and lower halves differ in color.
  const std::uint8_t* up = image.pixel(100, 45);
  const std::uint8_t* down = image.pixel(100, 105);
  EXPECT_GT(
      std::abs(int(up[0]) - int(down[0])) + std::abs(int(up[1]) - int(down[1])) + std::abs(int(up[2]) - int(down[2])),
      40);
  // No temporary files left beside the output.
  int files = 0;
  for (const auto& entry : fs::directory_iterator(dir)) files += entry.path().extension() == ".png" ? 1 : 0;
  EXPECT_EQ(files, 1);
}

TEST(CliRender, SelectionIsDrawnBright) {
  const fs::path dir = test::temp_dir("cli_render_selection");
  const fs::path mesh = write_ball_off(dir, /*labels=*/false);
  const Surface s = test::icosphere(3);
  std::ostringstream sel;
  for (int v = 0; v < s.num_vertices(); ++v)
    if (s.vertices[v].z() > 0.7) sel << v << "\n";
  test::write_file(dir / "front.sel", sel.str());
  const fs::path with = dir / "with.png", without = dir / "without.png";
  auto r = test::run_graft("render '" + mesh.string() + "' --selection '" + (dir / "front.sel").string() +
                           "' --view front --width 120 --height 120 --out '" + with.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = test::run_graft("render '" + mesh.string() + "' --view front --width 120 --height 120 --out '" +
                      without.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_GT(count_pixels(render::read_png(with), is_selection), 500);
  EXPECT_EQ(count_pixels(render::read_png(without), is_selection), 0);
}

// The same ball in two folders, its three bands labeled alike but listed in the opposite order
// in the two label files: `graft render` colors each label by its name, so the two pictures are
// the same pixel for pixel (by position in the file, the top and bottom bands would swap colors).
TEST(CliRender, ALabelHasItsColorWhateverItsPlaceInTheLabelFile) {
  const fs::path root = test::temp_dir("cli_render_label_order");
  std::vector<fs::path> pictures;
  for (const bool reversed : {false, true}) {
    const fs::path dir = root / (reversed ? "reversed" : "listed");
    fs::create_directories(dir);
    const fs::path mesh = write_ball_off(dir, /*labels=*/false);
    const Surface s = test::icosphere(3);
    // "head" and "torso" have table colors, "tentacle" a hashed one.
    const std::vector<std::string> names = {"head", "torso", "tentacle"};
    std::vector<std::ostringstream> faces(names.size());
    for (int f = 0; f < s.num_faces(); ++f) {
      const double y = (s.vertices[s.faces[f][0]] + s.vertices[s.faces[f][1]] + s.vertices[s.faces[f][2]]).y() / 3;
      faces[y > 0.3 ? 0 : (y < -0.3 ? 2 : 1)] << (f + 1) << " ";
    }
    std::string text;
    for (std::size_t k = 0; k < names.size(); ++k) {
      const std::size_t i = reversed ? names.size() - 1 - k : k;
      text += names[i] + "\n" + faces[i].str() + "\n";
    }
    test::write_file(dir / "ball_labels.txt", text);
    const fs::path out = dir / "ball.png";
    const auto r = test::run_graft("render '" + mesh.string() + "' --width 160 --height 160 --view front --out '" +
                                   out.string() + "'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    pictures.push_back(out);
  }
  const render::Image a = render::read_png(pictures[0]), b = render::read_png(pictures[1]);
  test::CompareOptions exact;
  exact.shift = 0;
  exact.channel_tolerance = 0;
  exact.max_bad_fraction = 0.0;
  const test::ImageDiff diff = test::compare_images(a, b, exact);
  EXPECT_TRUE(diff.same_size);
  EXPECT_EQ(diff.bad_pixels, 0) << "largest difference " << diff.max_difference;
  // The bands do differ in color (the picture is not one flat color that would match anyway).
  const std::uint8_t* top = a.pixel(80, 35);
  const std::uint8_t* bottom = a.pixel(80, 125);
  EXPECT_GT(std::abs(int(top[0]) - int(bottom[0])) + std::abs(int(top[1]) - int(bottom[1])) +
                std::abs(int(top[2]) - int(bottom[2])),
            40);
}

TEST(CliRender, BadInputIsAnErrorLineAndExitOne) {
  const fs::path dir = test::temp_dir("cli_render_bad");
  const fs::path out = dir / "never.png";
  auto r = test::run_graft("render '" + (dir / "missing.off").string() + "' --out '" + out.string() + "'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("error:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("missing.off"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));

  test::write_file(dir / "broken.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n");
  r = test::run_graft("render '" + (dir / "broken.off").string() + "' --out '" + out.string() + "'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("error:"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));

  const fs::path mesh = write_ball_off(dir, false);
  test::write_file(dir / "far.sel", "0\n99999\n");
  r = test::run_graft("render '" + mesh.string() + "' --selection '" + (dir / "far.sel").string() + "' --out '" +
                      out.string() + "'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("99999"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(out));

  r = test::run_graft("render '" + mesh.string() + "' --view sideways --out '" + out.string() + "'");
  EXPECT_EQ(r.exit_code, 2) << "bad usage";
  r = test::run_graft("render '" + mesh.string() + "' --out '" + (dir / "no_such_dir" / "x.png").string() + "'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("error:"), std::string::npos) << r.err;
}

TEST(CliRender, WorksWithoutADisplay) {
  const fs::path dir = test::temp_dir("cli_render_nodisplay");
  const fs::path mesh = write_ball_off(dir, false);
  const char* display = std::getenv("DISPLAY");
  const std::string saved = display ? display : "";
  ::unsetenv("DISPLAY");  // the child inherits the environment
  const auto r =
      test::run_graft("render '" + mesh.string() + "' --width 64 --height 64 --out '" + (dir / "a.png").string() + "'");
  if (display) ::setenv("DISPLAY", saved.c_str(), 1);
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir / "a.png"));
}

}  // namespace
}  // namespace graft
