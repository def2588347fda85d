#include "render/drawable_mesh.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <string>
#include <utility>

#include "core/util/error.hpp"

namespace graft::render {
namespace {

enum Attribute : GLuint { kPosition = 0, kNormal = 1, kColor = 2, kOverlay = 3, kScalar = 4, kFace = 5 };
enum Buffer {
  kPositionBuffer = 0,
  kNormalBuffer,
  kColorBuffer,
  kOverlayBuffer,
  kScalarBuffer,
  kFaceBuffer,
  kElementBuffer,
  kCornerBuffer,
  kBufferCount
};
enum Texture { kPositionTexture = 0, kIndexTexture };
constexpr std::uint32_t kNoFace = ~0u;

template <typename T>
void upload(GLenum target, GLuint buffer, const std::vector<T>& data) {
  glBindBuffer(target, buffer);
  glBufferData(target, static_cast<GLsizeiptr>(data.size() * sizeof(T)), data.empty() ? nullptr : data.data(),
               GL_DYNAMIC_DRAW);
}

void check_size(std::size_t size, std::size_t expected, const char* what) {
  if (size != expected) {
    throw InputError(std::string("render mesh: ") + what + " has " + std::to_string(size) + " entries, expected " +
                     std::to_string(expected));
  }
}

// Every directed edge appears once and its reverse once (closed, consistently oriented), and
// the enclosed volume is positive (faces counter-clockwise from outside).
bool is_closed_outward(const std::vector<glm::vec3>& positions, const std::vector<std::array<std::uint32_t, 3>>& tris) {
  if (tris.empty()) return false;
  std::vector<std::uint64_t> edges;
  edges.reserve(tris.size() * 3);
  double volume = 0.0;
  for (const auto& t : tris) {
    for (int k = 0; k < 3; ++k) edges.push_back(std::uint64_t{t[k]} << 32 | t[(k + 1) % 3]);
    volume +=
        glm::dot(glm::dvec3(positions[t[0]]), glm::cross(glm::dvec3(positions[t[1]]), glm::dvec3(positions[t[2]])));
  }
  if (!(volume > 0.0)) return false;
  std::sort(edges.begin(), edges.end());
  if (std::adjacent_find(edges.begin(), edges.end()) != edges.end()) return false;
  return std::all_of(edges.begin(), edges.end(), [&](std::uint64_t e) {
    return std::binary_search(edges.begin(), edges.end(), (e << 32) | (e >> 32));
  });
}

}  // namespace

template <typename T>
std::vector<T> DrawableMesh::per_gpu_vertex(const std::vector<T>& per_vertex) const {
  std::vector<T> out(per_vertex);
  out.reserve(per_vertex.size() + copied_from_.size());
  for (std::uint32_t v : copied_from_) out.push_back(per_vertex[v]);
  return out;
}

void DrawableMesh::touch() {
  static std::atomic<std::uint64_t> next{1};
  revision_ = next++;
}

DrawableMesh::DrawableMesh(const MeshData& data) {
  data.validate();
  touch();
  triangles_ = data.triangles;
  positions_ = data.positions;
  bounds_ = bounds_of(data.positions);
  closed_outward_ = is_closed_outward(positions_, triangles_);
  double edge_sum = 0.0;
  for (const auto& t : triangles_) {
    for (int k = 0; k < 3; ++k) edge_sum += glm::length(positions_[t[k]] - positions_[t[(k + 1) % 3]]);
  }
  mean_edge_length_ =
      triangles_.empty() ? 0.0f : static_cast<float>(edge_sum / (3.0 * static_cast<double>(triangles_.size())));

  // Each face starts with a vertex that starts no other face (see the header): the first free
  // corner, rotated to the front (the winding stays), or else a copy of its first corner.
  const auto n = static_cast<std::uint32_t>(positions_.size());
  std::vector<std::array<std::uint32_t, 3>> gpu_triangles(triangles_.size());
  provoked_face_.assign(n, kNoFace);
  for (std::size_t f = 0; f < triangles_.size(); ++f) {
    const auto& t = triangles_[f];
    int k = 0;
    while (k < 3 && provoked_face_[t[k]] != kNoFace) ++k;
    if (k < 3) {
      gpu_triangles[f] = {t[k], t[(k + 1) % 3], t[(k + 2) % 3]};
    } else {
      copied_from_.push_back(t[0]);
      provoked_face_.push_back(kNoFace);
      gpu_triangles[f] = {n + static_cast<std::uint32_t>(copied_from_.size() - 1), t[1], t[2]};
    }
    provoked_face_[gpu_triangles[f][0]] = static_cast<std::uint32_t>(f);
  }

  static_assert(sizeof(buffers_) / sizeof(buffers_[0]) == kBufferCount, "one buffer name per Buffer");
  glGenVertexArrays(1, &vao_);
  glGenBuffers(kBufferCount, buffers_);
  glGenTextures(2, textures_);
  glBindVertexArray(vao_);
  upload(GL_ARRAY_BUFFER, buffers_[kPositionBuffer], per_gpu_vertex(data.positions));
  glVertexAttribPointer(kPosition, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
  glEnableVertexAttribArray(kPosition);
  const std::vector<glm::vec3> normals =
      data.normals.empty() ? vertex_normals(data.positions, data.triangles) : data.normals;
  upload(GL_ARRAY_BUFFER, buffers_[kNormalBuffer], per_gpu_vertex(normals));
  glVertexAttribPointer(kNormal, 3, GL_FLOAT, GL_FALSE, 0, nullptr);
  glEnableVertexAttribArray(kNormal);
  std::vector<std::int32_t> face_ids(provoked_face_.size());
  for (std::size_t v = 0; v < face_ids.size(); ++v) {
    face_ids[v] = provoked_face_[v] == kNoFace ? -1 : static_cast<std::int32_t>(provoked_face_[v]);
  }
  upload(GL_ARRAY_BUFFER, buffers_[kFaceBuffer], face_ids);
  glVertexAttribIPointer(kFace, 1, GL_INT, 0, nullptr);
  glEnableVertexAttribArray(kFace);
  // The faces cluster by cluster (part of the vertex array's state); the corners in face order
  // for the wireframe, which finds them by face index.
  clusters_ = build_clusters(positions_, triangles_);
  std::vector<std::array<std::uint32_t, 3>> elements(gpu_triangles.size());
  for (std::size_t i = 0; i < elements.size(); ++i) elements[i] = gpu_triangles[clusters_.order[i]];
  upload(GL_ELEMENT_ARRAY_BUFFER, buffers_[kElementBuffer], elements);
  glBindVertexArray(0);
  upload(GL_ARRAY_BUFFER, buffers_[kCornerBuffer], gpu_triangles);

  // The wireframe reads the corners of the face being shaded.
  glBindTexture(GL_TEXTURE_BUFFER, textures_[kPositionTexture]);
  glTexBuffer(GL_TEXTURE_BUFFER, GL_R32F, buffers_[kPositionBuffer]);  // RGB32F needs OpenGL 4.0
  glBindTexture(GL_TEXTURE_BUFFER, textures_[kIndexTexture]);
  glTexBuffer(GL_TEXTURE_BUFFER, GL_R32UI, buffers_[kCornerBuffer]);
  glBindTexture(GL_TEXTURE_BUFFER, 0);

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
    for (int i = 0; i < kBufferCount; ++i) buffers_[i] = std::exchange(other.buffers_[i], 0);
    for (int i = 0; i < 2; ++i) textures_[i] = std::exchange(other.textures_[i], 0);
    triangles_ = std::move(other.triangles_);
    positions_ = std::move(other.positions_);
    copied_from_ = std::move(other.copied_from_);
    provoked_face_ = std::move(other.provoked_face_);
    clusters_ = std::move(other.clusters_);
    bounds_ = other.bounds_;
    has_vertex_colors_ = other.has_vertex_colors_;
    has_face_colors_ = other.has_face_colors_;
    has_overlay_ = other.has_overlay_;
    has_scalar_ = other.has_scalar_;
    closed_outward_ = other.closed_outward_;
    mean_edge_length_ = other.mean_edge_length_;
    revision_ = std::exchange(other.revision_, 0);
    scalar_min_ = other.scalar_min_;
    scalar_max_ = other.scalar_max_;
  }
  return *this;
}

void DrawableMesh::release() {
  if (vao_ == 0) return;
  glDeleteTextures(2, textures_);
  glDeleteBuffers(kBufferCount, buffers_);
  glDeleteVertexArrays(1, &vao_);
  vao_ = 0;
  std::fill(std::begin(buffers_), std::end(buffers_), 0u);
  std::fill(std::begin(textures_), std::end(textures_), 0u);
}

void DrawableMesh::set_vertex_colors(const std::vector<Rgb8>& per_vertex) {
  if (per_vertex.empty()) {
    touch();
    has_vertex_colors_ = false;
    return;
  }
  check_size(per_vertex.size(), positions_.size(), "vertex_colors");
  touch();
  has_vertex_colors_ = true;
  has_face_colors_ = false;
  upload_colors(per_gpu_vertex(per_vertex));
}

void DrawableMesh::set_face_colors(const std::vector<Rgb8>& per_face) {
  if (per_face.empty()) {
    touch();
    has_face_colors_ = false;
    return;
  }
  check_size(per_face.size(), triangles_.size(), "face_colors");
  touch();
  has_face_colors_ = true;
  has_vertex_colors_ = false;
  // Each face's color on the vertex that starts it (a flat attribute); the others are not read.
  std::vector<Rgb8> per_vertex(provoked_face_.size(), Rgb8{0, 0, 0});
  for (std::size_t v = 0; v < per_vertex.size(); ++v) {
    if (provoked_face_[v] != kNoFace) per_vertex[v] = per_face[provoked_face_[v]];
  }
  upload_colors(per_vertex);
}

void DrawableMesh::upload_colors(const std::vector<Rgb8>& per_gpu_vertex) {
  glBindVertexArray(vao_);
  upload(GL_ARRAY_BUFFER, buffers_[kColorBuffer], per_gpu_vertex);
  glVertexAttribPointer(kColor, 3, GL_UNSIGNED_BYTE, GL_TRUE, 0, nullptr);
  glBindVertexArray(0);
}

void DrawableMesh::set_overlay(const std::vector<Rgba8>& per_vertex) {
  if (!per_vertex.empty()) check_size(per_vertex.size(), positions_.size(), "overlay");
  touch();
  // An overlay with nothing on it is no overlay: draws pick the cheaper shader variant.
  has_overlay_ = std::any_of(per_vertex.begin(), per_vertex.end(), [](const Rgba8& c) { return c[3] != 0; });
  if (!has_overlay_) return;
  // Premultiplied, so that the color does not darken where alpha fades out between vertices.
  std::vector<Rgba8> premultiplied = per_vertex;
  for (Rgba8& c : premultiplied) {
    for (int i = 0; i < 3; ++i) c[i] = static_cast<std::uint8_t>((c[i] * c[3] + 127) / 255);
  }
  glBindVertexArray(vao_);
  upload(GL_ARRAY_BUFFER, buffers_[kOverlayBuffer], per_gpu_vertex(premultiplied));
  glVertexAttribPointer(kOverlay, 4, GL_UNSIGNED_BYTE, GL_TRUE, 0, nullptr);
  glBindVertexArray(0);
}

void DrawableMesh::set_scalar(const std::vector<float>& per_vertex) {
  if (!per_vertex.empty()) check_size(per_vertex.size(), positions_.size(), "scalar");
  touch();
  has_scalar_ = !per_vertex.empty();
  if (!has_scalar_) return;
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
  upload(GL_ARRAY_BUFFER, buffers_[kScalarBuffer], per_gpu_vertex(per_vertex));
  glVertexAttribPointer(kScalar, 1, GL_FLOAT, GL_FALSE, 0, nullptr);
  glBindVertexArray(0);
}

void DrawableMesh::bind() const {
  glBindVertexArray(vao_);
  // Absent quantities read a constant generic attribute instead of an array.
  auto toggle = [](GLuint index, bool on) {
    if (on)
      glEnableVertexAttribArray(index);
    else
      glDisableVertexAttribArray(index);
  };
  toggle(kColor, has_vertex_colors_ || has_face_colors_);
  toggle(kOverlay, has_overlay_);
  toggle(kScalar, has_scalar_);
  glVertexAttrib4f(kColor, 1.0f, 1.0f, 1.0f, 1.0f);
  glVertexAttrib4f(kOverlay, 0.0f, 0.0f, 0.0f, 0.0f);
  glVertexAttrib1f(kScalar, 0.0f);
  const int units[2] = {kPositionUnit, kIndexUnit};
  for (int i = 0; i < 2; ++i) {
    glActiveTexture(static_cast<GLenum>(GL_TEXTURE0 + units[i]));
    glBindTexture(GL_TEXTURE_BUFFER, textures_[i]);
  }
  glActiveTexture(GL_TEXTURE0);
}

}  // namespace graft::render
