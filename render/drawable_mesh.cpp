#include "render/drawable_mesh.hpp"

#include <algorithm>
#include <cmath>
#include <string>
#include <utility>

#include "core/util/error.hpp"

namespace graft::render {
namespace {

enum Attribute : GLuint { kPosition = 0, kNormal = 1, kColor = 2, kOverlay = 3, kScalar = 4 };

template <typename T>
std::vector<T> per_corner(const std::vector<T>& per_vertex, const std::vector<std::array<std::uint32_t, 3>>& tris) {
  std::vector<T> out;
  out.reserve(tris.size() * 3);
  for (const auto& t : tris) {
    for (std::uint32_t v : t) out.push_back(per_vertex[v]);
  }
  return out;
}

template <typename T>
std::vector<T> per_corner_of_faces(const std::vector<T>& per_face) {
  std::vector<T> out;
  out.reserve(per_face.size() * 3);
  for (const T& c : per_face) out.insert(out.end(), 3, c);
  return out;
}

}  // namespace

template <typename T>
void DrawableMesh::upload(GLuint buffer, const std::vector<T>& data) {
  glBindBuffer(GL_ARRAY_BUFFER, buffer);
  glBufferData(GL_ARRAY_BUFFER, static_cast<GLsizeiptr>(data.size() * sizeof(T)), data.empty() ? nullptr : data.data(),
               GL_DYNAMIC_DRAW);
}

DrawableMesh::DrawableMesh(const MeshData& data) {
  data.validate();
  triangles_ = data.triangles;
  vertex_count_ = data.positions.size();
  bounds_ = bounds_of(data.positions);
  positions_ = data.positions;

  glGenVertexArrays(1, &vao_);
  glGenBuffers(5, buffers_);
  glBindVertexArray(vao_);
  upload(buffers_[kPosition], per_corner(data.positions, triangles_));
  glVertexAttribPointer(kPosition, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
  glEnableVertexAttribArray(kPosition);
  const std::vector<glm::vec3> normals =
      data.normals.empty() ? vertex_normals(data.positions, data.triangles) : data.normals;
  upload(buffers_[kNormal], per_corner(normals, triangles_));
  glVertexAttribPointer(kNormal, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
  glEnableVertexAttribArray(kNormal);
  glBindVertexArray(0);

  if (!data.face_colors.empty()) {
    set_face_colors(data.face_colors);
  } else {
    set_vertex_colors(data.vertex_colors);
  }
  set_overlay(data.overlay);
  set_scalar(data.scalar);
  check_gl("DrawableMesh upload");
}

DrawableMesh::~DrawableMesh() { release(); }

DrawableMesh::DrawableMesh(DrawableMesh&& other) noexcept { *this = std::move(other); }

DrawableMesh& DrawableMesh::operator=(DrawableMesh&& other) noexcept {
  if (this != &other) {
    release();
    vao_ = std::exchange(other.vao_, 0);
    for (int i = 0; i < 5; ++i) buffers_[i] = std::exchange(other.buffers_[i], 0);
    triangles_ = std::move(other.triangles_);
    vertex_count_ = other.vertex_count_;
    positions_ = std::move(other.positions_);
    bounds_ = other.bounds_;
    has_colors_ = other.has_colors_;
    has_overlay_ = other.has_overlay_;
    has_scalar_ = other.has_scalar_;
    scalar_min_ = other.scalar_min_;
    scalar_max_ = other.scalar_max_;
  }
  return *this;
}

void DrawableMesh::release() {
  if (vao_ == 0) return;
  glDeleteBuffers(5, buffers_);
  glDeleteVertexArrays(1, &vao_);
  vao_ = 0;
  std::fill(std::begin(buffers_), std::end(buffers_), 0u);
}

static void check_size(std::size_t size, std::size_t expected, const char* what) {
  if (size != expected) {
    throw InputError(std::string("render mesh: ") + what + " has " + std::to_string(size) + " entries, expected " +
                     std::to_string(expected));
  }
}

void DrawableMesh::set_vertex_colors(const std::vector<Rgb8>& per_vertex) {
  has_colors_ = !per_vertex.empty();
  if (!has_colors_) return;
  check_size(per_vertex.size(), vertex_count_, "vertex_colors");
  glBindVertexArray(vao_);
  upload(buffers_[kColor], per_corner(per_vertex, triangles_));
  glVertexAttribPointer(kColor, 3, GL_UNSIGNED_BYTE, GL_TRUE, 0, nullptr);
  glBindVertexArray(0);
}

void DrawableMesh::set_face_colors(const std::vector<Rgb8>& per_face) {
  has_colors_ = !per_face.empty();
  if (!has_colors_) return;
  check_size(per_face.size(), triangles_.size(), "face_colors");
  glBindVertexArray(vao_);
  upload(buffers_[kColor], per_corner_of_faces(per_face));
  glVertexAttribPointer(kColor, 3, GL_UNSIGNED_BYTE, GL_TRUE, 0, nullptr);
  glBindVertexArray(0);
}

void DrawableMesh::set_overlay(const std::vector<Rgba8>& per_vertex) {
  has_overlay_ = !per_vertex.empty();
  if (!has_overlay_) return;
  check_size(per_vertex.size(), vertex_count_, "overlay");
  glBindVertexArray(vao_);
  // Premultiplied, so that the color does not darken where alpha fades out between vertices.
  std::vector<Rgba8> premultiplied = per_corner(per_vertex, triangles_);
  for (Rgba8& c : premultiplied) {
    for (int i = 0; i < 3; ++i) c[i] = static_cast<std::uint8_t>((c[i] * c[3] + 127) / 255);
  }
  upload(buffers_[kOverlay], premultiplied);
  glVertexAttribPointer(kOverlay, 4, GL_UNSIGNED_BYTE, GL_TRUE, 0, nullptr);
  glBindVertexArray(0);
}

void DrawableMesh::set_scalar(const std::vector<float>& per_vertex) {
  has_scalar_ = !per_vertex.empty();
  if (!has_scalar_) return;
  check_size(per_vertex.size(), vertex_count_, "scalar");
  scalar_min_ = 0.0f;
  scalar_max_ = 1.0f;
  bool first = true;
  for (float s : per_vertex) {
    if (!std::isfinite(s)) continue;
    scalar_min_ = first ? s : std::min(scalar_min_, s);
    scalar_max_ = first ? s : std::max(scalar_max_, s);
    first = false;
  }
  glBindVertexArray(vao_);
  upload(buffers_[kScalar], per_corner(per_vertex, triangles_));
  glVertexAttribPointer(kScalar, 1, GL_FLOAT, GL_FALSE, 0, nullptr);
  glBindVertexArray(0);
}

void DrawableMesh::bind() const {
  glBindVertexArray(vao_);
  // Absent quantities read a constant generic attribute instead of an array.
  auto toggle = [](GLuint index, bool on) {
    if (on) glEnableVertexAttribArray(index);
    else glDisableVertexAttribArray(index);
  };
  toggle(kColor, has_colors_);
  toggle(kOverlay, has_overlay_);
  toggle(kScalar, has_scalar_);
  glVertexAttrib4f(kColor, 1.0f, 1.0f, 1.0f, 1.0f);
  glVertexAttrib4f(kOverlay, 0.0f, 0.0f, 0.0f, 0.0f);
  glVertexAttrib1f(kScalar, 0.0f);
}

}  // namespace graft::render
