// Screenshot tests through OSMesa: a generated sphere, checked pixel by pixel and against
// golden images (tests/support/golden.hpp says how to regenerate those).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <string>

#include "core/synth/creature.hpp"
#include "core/util/error.hpp"
#include "render/offscreen.hpp"
#include "render/palette.hpp"
#include "tests/support/golden.hpp"
#include "tests/support/test_support.hpp"

namespace graft::render {
namespace {

int channel_distance(const std::uint8_t* p, const Rgb8& c) {
  int d = 0;
  for (int i = 0; i < 3; ++i) d = std::max(d, std::abs(int(p[i]) - int(c[i])));
  return d;
}

// GRAFT_TEST_DUMP=DIR writes the pictures of these tests there, to look at them.
void dump(const Image& image, const std::string& name) {
  if (const char* dir = std::getenv("GRAFT_TEST_DUMP"); dir && *dir)
    write_png(image, std::string(dir) + "/" + name + ".png");
}

MeshData sphere(int subdivisions = 3) { return mesh_data_from(test::icosphere(subdivisions)); }

// Faces colored by octant-like bands so that label borders show.
std::vector<Rgb8> banded_face_colors(const MeshData& mesh) {
  std::vector<Rgb8> colors;
  for (const auto& t : mesh.triangles) {
    const glm::vec3 c = (mesh.positions[t[0]] + mesh.positions[t[1]] + mesh.positions[t[2]]) / 3.0f;
    const int band = c.y > 0.45f ? 0 : (c.y < -0.45f ? 2 : (c.x > 0 ? 1 : 3));
    colors.push_back(label_color(band));
  }
  return colors;
}

std::vector<Rgba8> front_cap_overlay(const MeshData& mesh, float z_min) {
  std::vector<Rgba8> overlay(mesh.positions.size(), Rgba8{0, 0, 0, 0});
  for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
    if (mesh.positions[v].z > z_min) overlay[v] = kSelectionOverlay;
  }
  return overlay;
}

class Offscreen : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { offscreen_ = new OffscreenRenderer(); }
  static void TearDownTestSuite() {
    delete offscreen_;
    offscreen_ = nullptr;
  }
  static OffscreenRenderer* offscreen_;
};
OffscreenRenderer* Offscreen::offscreen_ = nullptr;

TEST_F(Offscreen, ContextIsCoreProfile33OrBetter) {
  const std::string description = offscreen_->context().description();
  EXPECT_NE(description.find("Core Profile"), std::string::npos) << description;
}

TEST_F(Offscreen, BackgroundCornersAndShadedCenter) {
  const DrawableMesh mesh(sphere());
  OffscreenSettings settings;
  settings.width = 200;
  settings.height = 150;
  settings.view = View::front;
  const Image image = offscreen_->render(mesh, settings);
  ASSERT_EQ(image.width, 200);
  ASSERT_EQ(image.height, 150);
  const Renderer& r = offscreen_->renderer();
  EXPECT_LE(channel_distance(image.pixel(0, 0), r.background_at(0, 150)), 2);
  EXPECT_LE(channel_distance(image.pixel(199, 0), r.background_at(0, 150)), 2);
  EXPECT_LE(channel_distance(image.pixel(0, 149), r.background_at(149, 150)), 2);
  EXPECT_LE(channel_distance(image.pixel(199, 149), r.background_at(149, 150)), 2);
  // The center is the sphere, lit (not black) and not background.
  const std::uint8_t* center = image.pixel(100, 75);
  EXPECT_GT(channel_distance(center, r.background_at(75, 150)), 8);
  EXPECT_GT(int(center[0]) + int(center[1]) + int(center[2]), 3 * 100);
  // The sphere is lit from the upper left: that side is brighter than the lower right.
  const std::uint8_t* upper_left = image.pixel(100 - 35, 75 - 35);
  const std::uint8_t* lower_right = image.pixel(100 + 35, 75 + 35);
  EXPECT_GT(int(upper_left[0]) + upper_left[1] + upper_left[2], int(lower_right[0]) + lower_right[1] + lower_right[2]);
}

TEST_F(Offscreen, SelectionOverlayShowsItsColor) {
  MeshData data = sphere();
  data.overlay = front_cap_overlay(data, 0.8f);
  DrawableMesh mesh(data);
  OffscreenSettings settings;
  settings.width = 160;
  settings.height = 160;
  settings.view = View::front;
  Image with = offscreen_->render(mesh, settings);
  dump(with, "selection");
  const std::uint8_t* c = with.pixel(80, 80);
  EXPECT_GT(int(c[0]), int(c[1]) + 80) << "center should be the red-orange selection";
  EXPECT_GT(int(c[0]), int(c[2]) + 80);
  // Off the cap (near the rim) the sphere keeps its clay color.
  const std::uint8_t* rim = with.pixel(80, 18);
  EXPECT_LT(std::abs(int(rim[0]) - int(rim[1])), 40);
  // Hidden overlay: the center is clay again.
  settings.draw.show_overlay = false;
  Image without = offscreen_->render(mesh, settings);
  EXPECT_LT(std::abs(int(without.pixel(80, 80)[0]) - int(without.pixel(80, 80)[1])), 40);
  // Removing the overlay array does the same.
  mesh.set_overlay({});
  settings.draw.show_overlay = true;
  EXPECT_TRUE(test::images_match(offscreen_->render(mesh, settings), without));
}

TEST_F(Offscreen, FaceColorsAreCrispAndHeatMapAndWireframeDraw) {
  MeshData data = sphere();
  data.face_colors = banded_face_colors(data);
  data.scalar.resize(data.positions.size());
  for (std::size_t v = 0; v < data.positions.size(); ++v) data.scalar[v] = data.positions[v].y;
  DrawableMesh mesh(data);
  OffscreenSettings settings;
  settings.width = 160;
  settings.height = 160;
  settings.view = View::front;
  const Image labels = offscreen_->render(mesh, settings);
  settings.draw.color_mode = ColorMode::scalar;
  const Image heat = offscreen_->render(mesh, settings);
  // Viridis: the top (high y) is yellow, the bottom is dark blue-purple.
  const std::uint8_t* top = heat.pixel(80, 35);
  const std::uint8_t* bottom = heat.pixel(80, 125);
  EXPECT_GT(int(top[1]), int(bottom[1]) + 60);
  EXPECT_GT(int(top[0]) + top[1], int(bottom[0]) + bottom[1] + 120);
  EXPECT_GT(int(bottom[2]), int(bottom[1]));
  settings.draw.color_mode = ColorMode::colors;
  settings.draw.wireframe = true;
  settings.draw.shading = Shading::flat;
  const Image wire = offscreen_->render(mesh, settings);
  dump(labels, "labels");
  dump(heat, "heat");
  dump(wire, "wire");
  EXPECT_FALSE(test::images_match(labels, heat));
  EXPECT_FALSE(test::images_match(labels, wire));
}

TEST_F(Offscreen, PickingFindsTheFaceUnderThePixel) {
  const MeshData data = sphere();
  const DrawableMesh mesh(data);
  OffscreenSettings settings;
  settings.width = 120;
  settings.height = 100;
  settings.view = View::front;
  const OrbitCamera camera = framed_camera(mesh, settings);
  const PickResult hit = offscreen_->renderer().pick(mesh, camera, 120, 100, 60, 50);
  ASSERT_TRUE(hit.hit);
  ASSERT_GE(hit.face, 0);
  ASSERT_LT(hit.face, static_cast<int>(data.triangles.size()));
  EXPECT_NEAR(hit.barycentric.x + hit.barycentric.y + hit.barycentric.z, 1.0f, 1e-4f);
  // The picked point lies on the near side of the unit sphere, in front of the center.
  EXPECT_NEAR(glm::length(hit.point), 1.0f, 0.02f);
  EXPECT_GT(hit.point.z, 0.95f);
  // ... and inside the picked triangle.
  const auto& t = data.triangles[hit.face];
  const glm::vec3 from_bary = hit.barycentric.x * data.positions[t[0]] + hit.barycentric.y * data.positions[t[1]] +
                              hit.barycentric.z * data.positions[t[2]];
  EXPECT_LT(glm::length(from_bary - hit.point), 0.01f);
  EXPECT_FALSE(offscreen_->renderer().pick(mesh, camera, 120, 100, 1, 1).hit);
  EXPECT_FALSE(offscreen_->renderer().pick(mesh, camera, 120, 100, -1, 500).hit);
}

// Each face's color rides on its own first vertex (copies where its corners are all taken):
// every pixel shows the color of the face picked under it.
TEST_F(Offscreen, EveryPixelShowsTheColorOfItsOwnFace) {
  MeshData data = sphere(2);
  const Rgb8 primaries[3] = {Rgb8{255, 0, 0}, Rgb8{0, 255, 0}, Rgb8{0, 0, 255}};
  for (std::size_t f = 0; f < data.triangles.size(); ++f) data.face_colors.push_back(primaries[(f * 7) % 3]);
  const DrawableMesh mesh(data);
  OffscreenSettings settings;
  settings.width = 96;
  settings.height = 96;
  settings.view = View::front;
  settings.samples = 0;
  const Image image = offscreen_->render(mesh, settings);
  const OrbitCamera camera = framed_camera(mesh, settings);
  int checked = 0, wrong = 0;
  for (int y = 4; y < 96; y += 5) {
    for (int x = 4; x < 96; x += 5) {
      const PickResult hit = offscreen_->renderer().pick(mesh, camera, 96, 96, x, y);
      if (!hit.hit) continue;
      const std::uint8_t* p = image.pixel(x, y);
      const int dominant = p[0] >= p[1] && p[0] >= p[2] ? 0 : (p[1] >= p[2] ? 1 : 2);
      ++checked;
      if (dominant != static_cast<int>((static_cast<std::size_t>(hit.face) * 7) % 3)) ++wrong;
    }
  }
  EXPECT_GT(checked, 150);
  EXPECT_EQ(wrong, 0) << "of " << checked << " pixels";
}

TEST_F(Offscreen, OnlyClosedOutwardMeshesAreCulled) {
  MeshData data = sphere(1);
  EXPECT_TRUE(DrawableMesh(data).closed_outward());
  MeshData inward = data;
  for (auto& t : inward.triangles) std::swap(t[1], t[2]);
  EXPECT_FALSE(DrawableMesh(inward).closed_outward());
  MeshData open = data;
  open.triangles.pop_back();
  EXPECT_FALSE(DrawableMesh(open).closed_outward());
  // Not culled, the inward-wound sphere still covers the middle of the picture.
  OffscreenSettings settings;
  settings.width = 64;
  settings.height = 64;
  const Image image = offscreen_->render(DrawableMesh(inward), settings);
  EXPECT_GT(channel_distance(image.pixel(32, 32), offscreen_->renderer().background_at(32, 64)), 20);
}

// Leaving out the clusters that cannot be seen (render/clusters.hpp) changes no pixel: a closed
// mesh (back faces culled) and an open one (two-sided), from around, from close up (parts
// outside the picture) and with the wireframe.
TEST_F(Offscreen, ClusterCullingLeavesEveryPixelAsItWas) {
  MeshData closed = sphere(4);
  closed.face_colors = banded_face_colors(closed);
  MeshData open = closed;
  for (int k = 0; k < 200; ++k) {
    open.triangles.pop_back();
    open.face_colors.pop_back();
  }
  int views = 0;
  for (const MeshData* data : {&closed, &open}) {
    const DrawableMesh mesh(*data);
    for (const float zoom : {1.0f, 0.3f}) {
      for (const float yaw : {0.0f, 2.2f, 4.0f}) {
        OrbitCamera camera;
        camera.frame(mesh.bounds(), 1.25f);
        camera.yaw = yaw;
        camera.pitch = yaw > 3.0f ? -0.7f : 0.4f;
        camera.zoom(zoom);
        DrawOptions options;
        options.wireframe = yaw > 3.0f;
        const Image culled = offscreen_->render(mesh, camera, 100, 80, options, 1);
        options.cull_clusters = false;
        const Image all = offscreen_->render(mesh, camera, 100, 80, options, 1);
        ASSERT_EQ(culled.rgba.size(), all.rgba.size());
        EXPECT_TRUE(culled.rgba == all.rgba) << "closed " << (data == &closed) << ", zoom " << zoom << ", yaw " << yaw;
        // ... while it did leave faces out: the far side of the closed sphere, the parts outside
        // the picture close up.
        std::size_t drawn = 0;
        for (const auto& run :
             visible_face_runs(mesh.clusters(), camera.projection_matrix(1.25f) * camera.view_matrix(), camera.eye(),
                               mesh.closed_outward())) {
          drawn += run[1];
        }
        if (data == &closed || zoom < 1.0f) {
          EXPECT_LT(drawn, mesh.face_count() * 3 / 4) << "zoom " << zoom << ", yaw " << yaw;
        }
        ++views;
      }
    }
  }
  EXPECT_EQ(views, 12);
}

TEST_F(Offscreen, InvalidMeshIsAnInputErrorAndEmptyMeshIsBackground) {
  MeshData bad = sphere(0);
  bad.triangles.push_back({0, 1, 999});
  EXPECT_THROW(DrawableMesh{bad}, InputError);
  MeshData wrong_colors = sphere(0);
  wrong_colors.vertex_colors.resize(3);
  EXPECT_THROW(DrawableMesh{wrong_colors}, InputError);

  const DrawableMesh empty{MeshData{}};
  OffscreenSettings settings;
  settings.width = 32;
  settings.height = 32;
  const Image image = offscreen_->render(empty, settings);
  EXPECT_LE(channel_distance(image.pixel(16, 16), offscreen_->renderer().background_at(16, 32)), 2);
}

TEST(RenderOffscreen, OneCallWithItsOwnContext) {
  OffscreenSettings settings;
  settings.width = 64;
  settings.height = 48;
  const Image image = render_offscreen(sphere(2), settings);
  EXPECT_EQ(image.width, 64);
  EXPECT_EQ(image.height, 48);
  MeshData bad = sphere(0);
  bad.triangles.push_back({0, 1, 999});
  EXPECT_THROW(render_offscreen(bad, settings), InputError);
}

// Golden images: assets/golden/*.png, regenerate with GRAFT_UPDATE_GOLDEN=1 (see golden.hpp).
TEST_F(Offscreen, GoldenSphereWithLabelsAndSelection) {
  MeshData data = sphere();
  data.face_colors = banded_face_colors(data);
  data.overlay = front_cap_overlay(data, 0.75f);
  const DrawableMesh mesh(data);
  OffscreenSettings settings;
  settings.width = 160;
  settings.height = 120;
  settings.view = View::iso;
  const Image image = offscreen_->render(mesh, settings);
  const std::string failure = test::check_golden(image, "sphere_labels_selection");
  EXPECT_TRUE(failure.empty()) << failure;
}

TEST_F(Offscreen, GoldenComparisonToleratesAShiftButNotAMissingOverlay) {
  MeshData data = sphere();
  data.face_colors = banded_face_colors(data);
  data.overlay = front_cap_overlay(data, 0.75f);
  DrawableMesh mesh(data);
  OffscreenSettings settings;
  settings.width = 160;
  settings.height = 120;
  settings.view = View::iso;
  const Image reference = offscreen_->render(mesh, settings);

  // The same picture moved one pixel right and one down.
  Image shifted = reference;
  for (int y = 0; y < shifted.height; ++y) {
    for (int x = 0; x < shifted.width; ++x) {
      const std::uint8_t* src = reference.pixel(std::max(x - 1, 0), std::max(y - 1, 0));
      std::copy(src, src + 4, shifted.pixel(x, y));
    }
  }
  EXPECT_TRUE(test::images_match(reference, shifted));

  mesh.set_overlay({});
  const Image no_overlay = offscreen_->render(mesh, settings);
  EXPECT_FALSE(test::images_match(reference, no_overlay));
  const test::ImageDiff diff = test::compare_images(reference, no_overlay);
  EXPECT_GT(diff.bad_pixels, 100);
}

TEST(OrbitCamera, StandardViewsAndFraming) {
  OrbitCamera camera;
  Bounds box;
  box.lo = glm::vec3(-1, -2, -1);
  box.hi = glm::vec3(3, 2, 1);
  box.empty = false;
  camera.frame(box, 1.0f);
  EXPECT_NEAR(camera.target.x, 1.0f, 1e-6f);
  const float r = box.radius();
  EXPECT_NEAR(camera.distance * std::sin(0.5f * camera.fov_y), 1.2f * r, 1e-4f);
  camera.set_view(View::front);
  EXPECT_GT(camera.eye().z, camera.target.z + 1.0f);
  camera.set_view(View::side);
  EXPECT_GT(camera.eye().x, camera.target.x + 1.0f);
  camera.set_view(View::top);
  EXPECT_GT(camera.eye().y, camera.target.y + 1.0f);
  EXPECT_TRUE(std::isfinite(camera.view_matrix()[0][0]));
  camera.set_view(View::iso);
  const glm::vec3 d = glm::normalize(camera.eye() - camera.target);
  EXPECT_NEAR(d.x, d.y, 1e-5f);
  EXPECT_NEAR(d.y, d.z, 1e-5f);
  EXPECT_THROW(parse_view("diagonal"), InputError);
  EXPECT_EQ(parse_view("top"), View::top);
}

TEST(OrbitCamera, FramePointsKeepsEveryPointInsideThePicture) {
  // A long thin box seen from the side: the bounding sphere would leave it tiny.
  std::vector<glm::vec3> points;
  for (int i = 0; i <= 20; ++i) {
    const float t = static_cast<float>(i) / 20.0f;
    points.emplace_back(4.0f * t - 1.0f, 0.3f * t, 0.2f);
    points.emplace_back(4.0f * t - 1.0f, -0.1f, -0.2f);
  }
  for (View view : {View::front, View::side, View::top, View::iso}) {
    OrbitCamera camera;
    camera.set_view(view);
    const float aspect = 1.6f;
    camera.frame_points(points, aspect, 1.0f);
    const glm::mat4 pv = camera.projection_matrix(aspect) * camera.view_matrix();
    float extent = 0.0f;
    for (const glm::vec3& p : points) {
      glm::vec4 c = pv * glm::vec4(p, 1.0f);
      c /= c.w;
      EXPECT_LE(std::fabs(c.x), 1.0f + 1e-4f);
      EXPECT_LE(std::fabs(c.y), 1.0f + 1e-4f);
      EXPECT_GT(c.z, -1.0f);
      EXPECT_LT(c.z, 1.0f);
      extent = std::max({extent, std::fabs(c.x), std::fabs(c.y)});
    }
    EXPECT_GT(extent, 0.99f) << "margin 1 touches the edge";
  }
}

TEST(Palette, LabelColorsAreDistinct) {
  auto distance = [](const Rgb8& a, const Rgb8& b) {
    int d = 0;
    for (int i = 0; i < 3; ++i) d += std::abs(int(a[i]) - int(b[i]));
    return d;
  };
  // The hand-picked twelve differ clearly from each other and from the selection overlay.
  const Rgb8 selection{kSelectionOverlay[0], kSelectionOverlay[1], kSelectionOverlay[2]};
  for (int a = 0; a < 12; ++a) {
    EXPECT_GT(distance(label_color(a), selection), 120) << a;
    for (int b = a + 1; b < 12; ++b) EXPECT_GT(distance(label_color(a), label_color(b)), 55) << a << " vs " << b;
  }
  // Beyond them, neighbors still differ.
  for (int a = 12; a < 40; ++a) EXPECT_GT(distance(label_color(a), label_color(a + 1)), 40) << a;
  EXPECT_EQ(parse_hex_color("#ff8000"), (Rgb8{255, 128, 0}));
  EXPECT_THROW(parse_hex_color("orange"), InputError);
}

// A label's color is its name's: case does not matter, and within each PSB category (the names
// as its label files spell them) and each generated family no two labels share a color.
TEST(Palette, LabelColorsFollowTheNameAndDifferWithinACategory) {
  EXPECT_EQ(label_color("upperLeg"), label_color("upperleg"));
  EXPECT_EQ(label_color("Tentacle"), label_color("tentacle"));  // a name outside the table
  EXPECT_EQ(label_color("tentacle"), label_color("tentacle"));
  EXPECT_NE(label_color("tentacle"), label_color("sucker"));
  const std::vector<std::vector<std::string>> categories = {
      {"wing", "stabilizer", "rudder", "body"},     // Airplane
      {"torso", "leg", "head", "back", "antenna"},  // Ant
      {"upperLeg", "upperArm", "torso", "lowerLeg", "lowerArm", "hand", "foot", "back", "head", "ear",
       "tail"},                                                                           // Armadillo
      {"wing", "tail", "head", "body", "leg"},                                            // Bird
      {"tail", "fin", "body"},                                                            // Fish
      {"torso", "leg", "head", "earhorn", "neck", "tail"},                                // FourLeg
      {"thumb", "hand", "finger1", "finger2", "finger3", "finger4"},                      // Hand
      {"upperleg", "upperarm", "torso", "lowerleg", "lowerarm", "head", "hand", "foot"},  // Human
      {"leg", "body"},                                                                    // Octopus
      {"torso", "leg", "head", "hand", "ear"},                                            // Teddy
      synth::family_labels("biped"),
      synth::family_labels("quadruped"),
  };
  for (const auto& names : categories) {
    for (std::size_t a = 0; a < names.size(); ++a)
      for (std::size_t b = a + 1; b < names.size(); ++b)
        EXPECT_NE(label_color(names[a]), label_color(names[b])) << names[a] << " vs " << names[b];
  }
}

}  // namespace
}  // namespace graft::render
