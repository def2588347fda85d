#pragma once
// A MeshData on the GPU. Triangles are expanded to three corners each so that face colors stay
// crisp, flat shading and the wireframe need no geometry shader, and gl_VertexID / 3 is the
// face index (picking). Needs a current OpenGL context for its whole life.
#include <cstddef>

#include "render/gl.hpp"
#include "render/mesh_data.hpp"

namespace graft::render {

class DrawableMesh {
 public:
  DrawableMesh() = default;
  explicit DrawableMesh(const MeshData& data);  // validates (InputError) and uploads
  ~DrawableMesh();
  DrawableMesh(DrawableMesh&& other) noexcept;
  DrawableMesh& operator=(DrawableMesh&& other) noexcept;
  DrawableMesh(const DrawableMesh&) = delete;
  DrawableMesh& operator=(const DrawableMesh&) = delete;

  // Replace one per-vertex (or per-face) quantity; an empty array removes it.
  void set_overlay(const std::vector<Rgba8>& per_vertex);
  void set_vertex_colors(const std::vector<Rgb8>& per_vertex);
  void set_face_colors(const std::vector<Rgb8>& per_face);
  void set_scalar(const std::vector<float>& per_vertex);

  bool valid() const { return vao_ != 0; }
  std::size_t face_count() const { return triangles_.size(); }
  std::size_t vertex_count() const { return vertex_count_; }
  const Bounds& bounds() const { return bounds_; }
  const std::vector<glm::vec3>& positions() const { return positions_; }  // CPU copy, for framing
  bool has_colors() const { return has_colors_; }
  bool has_overlay() const { return has_overlay_; }
  bool has_scalar() const { return has_scalar_; }
  float scalar_min() const { return scalar_min_; }
  float scalar_max() const { return scalar_max_; }

  // Binds the vertex array and sets constant attributes for absent quantities; then the
  // caller issues glDrawArrays(GL_TRIANGLES, 0, 3 * face_count()).
  void bind() const;

 private:
  void release();
  template <typename T>
  void upload(GLuint buffer, const std::vector<T>& per_corner);

  GLuint vao_ = 0;
  GLuint buffers_[5] = {0, 0, 0, 0, 0};  // position, normal, color, overlay, scalar
  std::vector<std::array<std::uint32_t, 3>> triangles_;  // kept to expand later updates
  std::size_t vertex_count_ = 0;
  std::vector<glm::vec3> positions_;
  Bounds bounds_;
  bool has_colors_ = false, has_overlay_ = false, has_scalar_ = false;
  float scalar_min_ = 0.0f, scalar_max_ = 1.0f;
};

}  // namespace graft::render
