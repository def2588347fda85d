#pragma once
// A MeshData on the GPU, drawn indexed: each vertex is shaded once however many faces share it
// (llvmpipe, the software rasterizer of headless runs, spends most of a big mesh's frame there).
// What belongs to a face (its label color, its index for picking and the wireframe) rides on
// its provoking vertex as a flat attribute: each face starts with a vertex that starts no other
// face, a copy where its corners are all taken (a closed mesh has about twice as many faces as
// vertices, so about half the vertices get a copy). gl_PrimitiveID would need no copies, but
// llvmpipe then re-assembles every triangle from three unshared vertices. The wireframe reads
// the face's corners from buffer textures over the positions and the indices. The element
// buffer holds the faces cluster by cluster (render/clusters.hpp), so that a draw can leave out
// the patches that cannot be seen. Needs a current OpenGL context for its whole life.
#include <cstddef>
#include <cstdint>

#include "render/clusters.hpp"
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

  // Replace one per-vertex (or per-face) quantity; an empty array removes it (so does an
  // overlay whose alpha is 0 everywhere).
  void set_overlay(const std::vector<Rgba8>& per_vertex);
  void set_vertex_colors(const std::vector<Rgb8>& per_vertex);
  void set_face_colors(const std::vector<Rgb8>& per_face);
  void set_scalar(const std::vector<float>& per_vertex);

  bool valid() const { return vao_ != 0; }
  // Changes whenever what a draw shows changes (a new mesh, a set_*); unique across meshes, so a
  // picture can be kept while the revisions it was drawn from stay the same.
  std::uint64_t revision() const { return revision_; }
  std::size_t face_count() const { return triangles_.size(); }
  std::size_t vertex_count() const { return positions_.size(); }
  const Bounds& bounds() const { return bounds_; }
  float mean_edge_length() const { return mean_edge_length_; }            // over face corners, in mesh units
  const std::vector<glm::vec3>& positions() const { return positions_; }  // CPU copy, for framing
  const std::vector<std::array<std::uint32_t, 3>>& triangles() const { return triangles_; }
  bool has_colors() const { return has_vertex_colors_ || has_face_colors_; }
  bool has_face_colors() const { return has_face_colors_; }
  bool has_overlay() const { return has_overlay_; }
  bool has_scalar() const { return has_scalar_; }
  float scalar_min() const { return scalar_min_; }
  float scalar_max() const { return scalar_max_; }
  // Closed, consistently oriented and facing outwards (positive volume): its back faces are
  // never seen from outside, so the renderer culls them.
  bool closed_outward() const { return closed_outward_; }
  // The faces' patches; ClusterSet::order is the order of the element buffer.
  const ClusterSet& clusters() const { return clusters_; }

  // Texture units the buffer textures are bound to by bind().
  static constexpr int kPositionUnit = 0, kIndexUnit = 1;

  // Binds the vertex array and the buffer textures and sets constant attributes for absent
  // quantities; then the caller sets glProvokingVertex(GL_FIRST_VERTEX_CONVENTION) and issues
  // glDrawElements(GL_TRIANGLES, 3 * face_count(), GL_UNSIGNED_INT, nullptr), or a part of it
  // in units of whole clusters.
  void bind() const;

 private:
  void release();
  void upload_colors(const std::vector<Rgb8>& per_gpu_vertex);  // vertex or face colors, one per GPU vertex
  template <typename T>
  std::vector<T> per_gpu_vertex(const std::vector<T>& per_vertex) const;

  GLuint vao_ = 0;
  // position, normal, color, overlay, scalar, face, element (cluster order), corners (face order)
  GLuint buffers_[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  GLuint textures_[2] = {0, 0};                          // positions, indices (buffer textures)
  std::vector<std::array<std::uint32_t, 3>> triangles_;  // as given (picking reports these corners)
  std::vector<glm::vec3> positions_;                     // as given
  std::vector<std::uint32_t> copied_from_;    // GPU vertex positions_.size() + i copies vertex copied_from_[i]
  std::vector<std::uint32_t> provoked_face_;  // GPU vertex -> the face it starts (or ~0u)
  ClusterSet clusters_;
  Bounds bounds_;
  bool has_vertex_colors_ = false, has_face_colors_ = false, has_overlay_ = false, has_scalar_ = false;
  bool closed_outward_ = false;
  float mean_edge_length_ = 0.0f;
  std::uint64_t revision_ = 0;
  void touch();  // takes the next revision
  float scalar_min_ = 0.0f, scalar_max_ = 1.0f;
};

}  // namespace graft::render
