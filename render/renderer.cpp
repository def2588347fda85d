#include "render/renderer.hpp"

#include <cmath>
#include <cstdint>
#include <glm/gtc/type_ptr.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "graft_shaders.hpp"

namespace graft::render {
namespace {

glm::vec3 srgb(const Rgb8& c) { return glm::vec3(c[0], c[1], c[2]) / 255.0f; }

GLint loc(GLuint program, const char* name) { return glGetUniformLocation(program, name); }

// Back faces of a closed mesh are hidden behind its front faces: not rasterizing them halves
// the per-triangle work. Open meshes are drawn two-sided.
void set_culling(const DrawableMesh& mesh) {
  if (mesh.closed_outward()) {
    glEnable(GL_CULL_FACE);
    glCullFace(GL_BACK);
  } else {
    glDisable(GL_CULL_FACE);
  }
}

// Draws the faces of the clusters that can show a pixel of the view volume of `view_projection`
// (render/clusters.hpp), one range per run of neighbouring visible clusters; or every face.
void draw_faces(const DrawableMesh& mesh, const glm::mat4& view_projection, const glm::vec3& eye, bool cull_clusters) {
  if (!cull_clusters) {
    glDrawElements(GL_TRIANGLES, static_cast<GLsizei>(3 * mesh.face_count()), GL_UNSIGNED_INT, nullptr);
    return;
  }
  const auto runs = visible_face_runs(mesh.clusters(), view_projection, eye, mesh.closed_outward());
  if (runs.empty()) return;
  std::vector<GLsizei> counts;
  std::vector<const void*> offsets;
  counts.reserve(runs.size());
  offsets.reserve(runs.size());
  for (const auto& [first, count] : runs) {
    counts.push_back(static_cast<GLsizei>(3 * count));
    offsets.push_back(reinterpret_cast<const void*>(std::uintptr_t{3} * sizeof(std::uint32_t) * first));
  }
  glMultiDrawElements(GL_TRIANGLES, counts.data(), GL_UNSIGNED_INT, offsets.data(), static_cast<GLsizei>(runs.size()));
}

}  // namespace

Renderer::Renderer() {
  if (!gl_loaded()) throw std::runtime_error("Renderer needs a current OpenGL context loaded through glad");
  background_program_ = link_program(shaders::background_vs, shaders::background_fs, "background");
  pick_program_ = link_program(
      with_defines(shaders::mesh_vs, "#define COLOR_MODE 0\n#define FACE_ID 1\n#define VERTEX_LIGHTING 0\n").c_str(),
      shaders::pick_fs, "pick");
  mesh_program(MeshVariant{});  // the default variant, so that a broken shader fails here
  glGenVertexArrays(1, &empty_vao_);
  check_gl("Renderer setup");
}

Renderer::~Renderer() {
  for (const auto& [key, program] : mesh_programs_) glDeleteProgram(program);
  glDeleteProgram(background_program_);
  glDeleteProgram(pick_program_);
  glDeleteVertexArrays(1, &empty_vao_);
  if (pick_fbo_) glDeleteFramebuffers(1, &pick_fbo_);
  GLuint rbs[] = {pick_face_rb_, pick_bary_rb_, pick_depth_rb_};
  for (GLuint rb : rbs) {
    if (rb) glDeleteRenderbuffers(1, &rb);
  }
}

Rgb8 Renderer::background_at(int row, int height) const {
  // The fragment shader interpolates from the bottom edge (0) to the top edge (1) at pixel centers.
  const float t = 1.0f - (static_cast<float>(row) + 0.5f) / static_cast<float>(height > 0 ? height : 1);
  Rgb8 out;
  for (int i = 0; i < 3; ++i) {
    const float v = (1.0f - t) * background_bottom[i] + t * background_top[i];
    out[i] = static_cast<std::uint8_t>(std::lround(v));
  }
  return out;
}

void Renderer::draw_background(const Viewport& vp, bool behind) {
  glViewport(vp.x, vp.y, vp.width, vp.height);
  if (behind) {
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LEQUAL);  // the gradient lies at depth 1: only where nothing was drawn
  } else {
    glDisable(GL_DEPTH_TEST);
  }
  glDepthMask(GL_FALSE);
  glUseProgram(background_program_);
  glUniform3fv(loc(background_program_, "u_top"), 1, glm::value_ptr(srgb(background_top)));
  glUniform3fv(loc(background_program_, "u_bottom"), 1, glm::value_ptr(srgb(background_bottom)));
  glBindVertexArray(empty_vao_);
  glDrawArrays(GL_TRIANGLES, 0, 3);
  glDepthMask(GL_TRUE);
  glDepthFunc(GL_LESS);
}

void Renderer::set_matrices(GLuint program, const OrbitCamera& camera, float aspect) {
  const glm::mat4 model_view = camera.view_matrix();
  const glm::mat3 normal_matrix = glm::transpose(glm::inverse(glm::mat3(model_view)));
  const glm::mat4 projection = camera.projection_matrix(aspect);
  glUniformMatrix4fv(loc(program, "u_model_view"), 1, GL_FALSE, glm::value_ptr(model_view));
  glUniformMatrix4fv(loc(program, "u_projection"), 1, GL_FALSE, glm::value_ptr(projection));
  glUniformMatrix3fv(loc(program, "u_normal_matrix"), 1, GL_FALSE, glm::value_ptr(normal_matrix));
}

void Renderer::draw(const DrawableMesh& mesh, const OrbitCamera& camera, const Viewport& vp,
                    const DrawOptions& options) {
  glViewport(vp.x, vp.y, vp.width, vp.height);
  if (options.clear_depth) {
    glEnable(GL_SCISSOR_TEST);
    glScissor(vp.x, vp.y, vp.width, vp.height);
    glClearDepth(1.0);
    glClear(GL_DEPTH_BUFFER_BIT);
    glDisable(GL_SCISSOR_TEST);
  }
  if (!mesh.valid() || mesh.face_count() == 0) {
    if (options.background) draw_background(vp);
    return;
  }

  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  set_culling(mesh);
  glDisable(GL_BLEND);
  MeshVariant variant;
  variant.flat = options.shading == Shading::flat;
  if (options.color_mode == ColorMode::colors && mesh.has_colors()) variant.color_mode = mesh.has_face_colors() ? 3 : 1;
  if (options.color_mode == ColorMode::scalar && mesh.has_scalar()) variant.color_mode = 2;
  variant.overlay = options.show_overlay && mesh.has_overlay();
  variant.wireframe = options.wireframe;
  // Lighting per vertex instead of per fragment where it looks the same: on closed meshes (no
  // back face shows, whose normal would flip per fragment) whose edges are a few pixels long on
  // the screen (at the distance of the orbit target). On llvmpipe it saves a few percent of a
  // large mesh's frame (docs/RENDER.md has the measurement).
  if (mesh.closed_outward() && !variant.flat && !variant.wireframe) {
    const float pixels_per_unit =
        static_cast<float>(vp.height) / (2.0f * camera.distance * std::tan(0.5f * camera.fov_y));
    variant.vertex_lighting = mesh.mean_edge_length() * pixels_per_unit < kVertexLightingEdgePixels;
  }
  const GLuint program = mesh_program(variant);
  glUseProgram(program);
  set_matrices(program, camera, vp.aspect());
  const glm::vec2 range = options.scalar_range.value_or(glm::vec2(mesh.scalar_min(), mesh.scalar_max()));
  glUniform3fv(loc(program, "u_base_color"), 1, glm::value_ptr(srgb(options.base_color)));
  glUniform2f(loc(program, "u_scalar_range"), range.x, range.y);
  glUniform3fv(loc(program, "u_wire_color"), 1, glm::value_ptr(srgb(options.wire_color)));
  glUniform1f(loc(program, "u_wire_width"), options.wire_width);

  mesh.bind();
  glProvokingVertex(GL_FIRST_VERTEX_CONVENTION);  // a face's flat attributes are on its first vertex
  draw_faces(mesh, camera.projection_matrix(vp.aspect()) * camera.view_matrix(), camera.eye(), options.cull_clusters);
  glBindVertexArray(0);
  glDisable(GL_CULL_FACE);
  // The background after the mesh, at the far plane: pixels the mesh covers fail the depth
  // test before their (per-pixel, on llvmpipe costly) shading.
  if (options.background) draw_background(vp, true);
  check_gl("Renderer::draw");
}

GLuint Renderer::mesh_program(const MeshVariant& v) {
  const int key = (v.flat ? 1 : 0) | (v.overlay ? 2 : 0) | (v.wireframe ? 4 : 0) | (v.vertex_lighting ? 8 : 0) |
                  (v.color_mode << 4);
  const auto found = mesh_programs_.find(key);
  if (found != mesh_programs_.end()) return found->second;
  const std::string defines =
      "#define FLAT " + std::to_string(v.flat ? 1 : 0) + "\n#define OVERLAY " + std::to_string(v.overlay ? 1 : 0) +
      "\n#define WIREFRAME " + std::to_string(v.wireframe ? 1 : 0) + "\n#define COLOR_MODE " +
      std::to_string(v.color_mode) + "\n#define FACE_ID " + std::to_string(v.wireframe ? 1 : 0) +
      "\n#define VERTEX_LIGHTING " + std::to_string(v.vertex_lighting ? 1 : 0) + "\n" + shaders::lighting;
  const GLuint program =
      link_program(with_defines(shaders::mesh_vs, defines).c_str(), with_defines(shaders::mesh_fs, defines).c_str(),
                   "mesh (" + std::to_string(key) + ")");
  GLint previous = 0;
  glGetIntegerv(GL_CURRENT_PROGRAM, &previous);
  glUseProgram(program);
  glUniform1i(loc(program, "u_positions"), DrawableMesh::kPositionUnit);
  glUniform1i(loc(program, "u_indices"), DrawableMesh::kIndexUnit);
  glUseProgram(static_cast<GLuint>(previous));
  mesh_programs_.emplace(key, program);
  return program;
}

void Renderer::ensure_pick_target(int width, int height) {
  if (pick_fbo_ && width == pick_width_ && height == pick_height_) return;
  if (!pick_fbo_) {
    glGenFramebuffers(1, &pick_fbo_);
    glGenRenderbuffers(1, &pick_face_rb_);
    glGenRenderbuffers(1, &pick_bary_rb_);
    glGenRenderbuffers(1, &pick_depth_rb_);
  }
  glBindRenderbuffer(GL_RENDERBUFFER, pick_face_rb_);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_R32UI, width, height);
  glBindRenderbuffer(GL_RENDERBUFFER, pick_bary_rb_);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA32F, width, height);
  glBindRenderbuffer(GL_RENDERBUFFER, pick_depth_rb_);
  glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, width, height);
  glBindFramebuffer(GL_FRAMEBUFFER, pick_fbo_);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, pick_face_rb_);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT1, GL_RENDERBUFFER, pick_bary_rb_);
  glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, pick_depth_rb_);
  const GLenum buffers[] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
  glDrawBuffers(2, buffers);
  if (glCheckFramebufferStatus(GL_FRAMEBUFFER) != GL_FRAMEBUFFER_COMPLETE) {
    throw std::runtime_error("picking framebuffer is incomplete");
  }
  pick_width_ = width;
  pick_height_ = height;
}

PickResult Renderer::pick(const DrawableMesh& mesh, const OrbitCamera& camera, int width, int height, int x, int y) {
  PickResult result;
  if (!mesh.valid() || mesh.face_count() == 0 || x < 0 || y < 0 || x >= width || y >= height) return result;

  GLint previous_fbo = 0;
  GLint previous_viewport[4] = {0, 0, 0, 0};
  glGetIntegerv(GL_FRAMEBUFFER_BINDING, &previous_fbo);
  glGetIntegerv(GL_VIEWPORT, previous_viewport);

  ensure_pick_target(width, height);
  glBindFramebuffer(GL_FRAMEBUFFER, pick_fbo_);
  glViewport(0, 0, width, height);
  const int gl_y = height - 1 - y;
  // Only the pixel under the cursor is rasterized: picking costs one pixel's worth of shading.
  glEnable(GL_SCISSOR_TEST);
  glScissor(x, gl_y, 1, 1);
  const GLuint zero[4] = {0, 0, 0, 0};
  const GLfloat none[4] = {0.0f, 0.0f, 0.0f, 1.0f};
  glClearBufferuiv(GL_COLOR, 0, zero);
  glClearBufferfv(GL_COLOR, 1, none);
  glClearDepth(1.0);
  glClear(GL_DEPTH_BUFFER_BIT);
  glEnable(GL_DEPTH_TEST);
  glDepthFunc(GL_LESS);
  glDisable(GL_BLEND);
  glUseProgram(pick_program_);
  set_matrices(pick_program_, camera, static_cast<float>(width) / static_cast<float>(height));
  set_culling(mesh);
  mesh.bind();
  glProvokingVertex(GL_FIRST_VERTEX_CONVENTION);  // a face's flat attributes are on its first vertex
  {
    // Only clusters that reach within 2 pixels of the picked one are drawn: the view volume
    // narrowed around it (as gluPickMatrix does), so a pick costs a small part of a frame.
    const float aspect = static_cast<float>(width) / static_cast<float>(height);
    const float nx = 2.0f * (static_cast<float>(x) + 0.5f) / static_cast<float>(width) - 1.0f;
    const float ny = 2.0f * (static_cast<float>(gl_y) + 0.5f) / static_cast<float>(height) - 1.0f;
    const float margin = 2.0f;  // pixels
    const float sx = static_cast<float>(width) / (2.0f * margin), sy = static_cast<float>(height) / (2.0f * margin);
    glm::mat4 narrow(1.0f);
    narrow[0][0] = sx;
    narrow[3][0] = -sx * nx;
    narrow[1][1] = sy;
    narrow[3][1] = -sy * ny;
    draw_faces(mesh, narrow * camera.projection_matrix(aspect) * camera.view_matrix(), camera.eye(), true);
  }
  glBindVertexArray(0);
  glDisable(GL_CULL_FACE);
  glDisable(GL_SCISSOR_TEST);

  GLuint face = 0;
  GLfloat depth[4] = {0, 0, 0, 1};
  glPixelStorei(GL_PACK_ALIGNMENT, 1);
  glReadBuffer(GL_COLOR_ATTACHMENT0);
  glReadPixels(x, gl_y, 1, 1, GL_RED_INTEGER, GL_UNSIGNED_INT, &face);
  glReadBuffer(GL_COLOR_ATTACHMENT1);
  glReadPixels(x, gl_y, 1, 1, GL_RGBA, GL_FLOAT, depth);
  glReadBuffer(GL_COLOR_ATTACHMENT0);

  glBindFramebuffer(GL_FRAMEBUFFER, static_cast<GLuint>(previous_fbo));
  glViewport(previous_viewport[0], previous_viewport[1], previous_viewport[2], previous_viewport[3]);
  check_gl("Renderer::pick");

  if (face == 0 || face > mesh.face_count()) return result;
  result.hit = true;
  result.face = static_cast<int>(face) - 1;
  const float aspect = static_cast<float>(width) / static_cast<float>(height);
  const glm::mat4 inverse = glm::inverse(camera.projection_matrix(aspect) * camera.view_matrix());
  const glm::vec4 ndc(2.0f * (static_cast<float>(x) + 0.5f) / static_cast<float>(width) - 1.0f,
                      2.0f * (static_cast<float>(gl_y) + 0.5f) / static_cast<float>(height) - 1.0f,
                      2.0f * depth[0] - 1.0f, 1.0f);
  const glm::vec4 world = inverse * ndc;
  result.point = glm::vec3(world) / world.w;
  // Barycentric coordinates of the point's projection onto the face, clamped into the face
  // (the depth buffer's precision can put the point a hair outside).
  const auto& t = mesh.triangles()[static_cast<std::size_t>(result.face)];
  const glm::vec3 a = mesh.positions()[t[0]], e0 = mesh.positions()[t[1]] - a, e1 = mesh.positions()[t[2]] - a;
  const glm::vec3 q = result.point - a;
  const float d00 = glm::dot(e0, e0), d01 = glm::dot(e0, e1), d11 = glm::dot(e1, e1);
  const float d20 = glm::dot(q, e0), d21 = glm::dot(q, e1);
  const float denominator = d00 * d11 - d01 * d01;
  glm::vec3 bary(1.0f / 3.0f);
  if (denominator > 0.0f) {
    const float v = (d11 * d20 - d01 * d21) / denominator, w = (d00 * d21 - d01 * d20) / denominator;
    bary = glm::max(glm::vec3(1.0f - v - w, v, w), glm::vec3(0.0f));
    bary /= bary.x + bary.y + bary.z;
  }
  result.barycentric = bary;
  return result;
}

}  // namespace graft::render
