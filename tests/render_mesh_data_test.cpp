#include "render/mesh_data.hpp"

#include <gtest/gtest.h>

#include "core/util/error.hpp"
#include "tests/support/test_support.hpp"

namespace graft::render {
namespace {

TEST(MeshData, FromSurfaceNormalsAndBounds) {
  const Surface sphere = test::icosphere(2);
  const MeshData data = mesh_data_from(sphere);
  ASSERT_EQ(data.positions.size(), sphere.vertices.size());
  ASSERT_EQ(data.triangles.size(), sphere.faces.size());
  const auto normals = vertex_normals(data.positions, data.triangles);
  for (std::size_t v = 0; v < normals.size(); ++v) {
    // On a sphere the vertex normal points outward, along the position.
    EXPECT_GT(glm::dot(normals[v], data.positions[v]), 0.98f) << v;
  }
  const Bounds b = bounds_of(data.positions);
  EXPECT_NEAR(b.radius(), 1.0f, 1e-4f) << "the sphere's own radius, not the box's half diagonal";
  EXPECT_NO_THROW(data.validate());
}

TEST(MeshData, VertexColorsFromFacesTakeTheMajority) {
  // Two triangles sharing the edge 1-2; vertex 1 also in a third face.
  const std::vector<std::array<std::uint32_t, 3>> tris = {{0, 1, 2}, {1, 3, 2}, {1, 4, 3}};
  const std::vector<Rgb8> faces = {{255, 0, 0}, {0, 0, 255}, {0, 0, 255}};
  const auto colors = vertex_colors_from_faces(5, tris, faces);
  EXPECT_EQ(colors[0], (Rgb8{255, 0, 0}));
  EXPECT_EQ(colors[1], (Rgb8{0, 0, 255}));
  EXPECT_EQ(colors[4], (Rgb8{0, 0, 255}));
}

TEST(MeshData, ValidateNamesTheBadArray) {
  MeshData data = mesh_data_from(test::octahedron());
  data.scalar.resize(2);
  try {
    data.validate();
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("scalar"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace graft::render
