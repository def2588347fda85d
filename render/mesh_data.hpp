#pragma once
// A mesh as the renderer wants it: plain arrays, nothing of labels or descriptors. Colors come
// in already chosen (render/palette.hpp helps); the app decides what they mean.
#include <array>
#include <cstdint>
#include <glm/glm.hpp>
#include <vector>

namespace graft {
struct Surface;
}

namespace graft::render {

using Rgb8 = std::array<std::uint8_t, 3>;
using Rgba8 = std::array<std::uint8_t, 4>;

struct MeshData {
  std::vector<glm::vec3> positions;                     // required
  std::vector<std::array<std::uint32_t, 3>> triangles;  // required, counter-clockwise from outside
  std::vector<glm::vec3> normals;                       // per vertex; empty = area-weighted face normals
  std::vector<Rgb8> vertex_colors;                      // per vertex, optional (interpolated across faces)
  std::vector<Rgb8> face_colors;                        // per face, optional; wins over vertex_colors (crisp borders)
  std::vector<Rgba8> overlay;                           // per vertex, optional; alpha 0 = no overlay there
  std::vector<float> scalar;                            // per vertex, optional; drawn by ColorMode::scalar

  // Throws InputError naming the first array whose size does not match, or an index out of range.
  void validate() const;
};

struct Bounds {
  glm::vec3 lo{0.0f};
  glm::vec3 hi{0.0f};
  bool empty = true;
  float sphere_radius = -1.0f;  // largest distance of a point from center(); < 0 = unknown
  glm::vec3 center() const { return 0.5f * (lo + hi); }
  // Radius of a sphere around center() holding everything: the points' own when known (tighter
  // than the box: a sphere's box corners are sqrt(3) out), else the half diagonal.
  float radius() const { return sphere_radius >= 0.0f ? sphere_radius : 0.5f * glm::length(hi - lo); }
};

Bounds bounds_of(const std::vector<glm::vec3>& positions);

// Area-weighted vertex normals (unit length; zero-area neighbourhoods get +Z).
std::vector<glm::vec3> vertex_normals(const std::vector<glm::vec3>& positions,
                                      const std::vector<std::array<std::uint32_t, 3>>& triangles);

// Positions and triangles of a core Surface (double -> float); colors left empty.
MeshData mesh_data_from(const Surface& surface);

// Per-vertex colors from per-face colors: each vertex takes the color of the face around it that
// is most common (ties: the lexicographically smaller color). For callers that need per-vertex colors.
std::vector<Rgb8> vertex_colors_from_faces(std::size_t vertex_count,
                                           const std::vector<std::array<std::uint32_t, 3>>& triangles,
                                           const std::vector<Rgb8>& face_colors);

}  // namespace graft::render
