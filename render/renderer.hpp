#pragma once
// The one mesh renderer of Graft, for the window and for headless pictures alike. It draws
// into whatever framebuffer is bound (the window's, or a RenderTarget) and picks faces.
// Needs a current OpenGL 3.3 core context, loaded through glad, for its whole life.
#include <map>
#include <optional>

#include "render/camera.hpp"
#include "render/drawable_mesh.hpp"
#include "render/palette.hpp"

namespace graft::render {

enum class Shading { smooth, flat };
enum class ColorMode {
  base,    // DrawOptions::base_color everywhere
  colors,  // the mesh's face or vertex colors (labels); base_color when it has none
  scalar,  // heat map (viridis) of the mesh's scalar; base_color when it has none
};

struct DrawOptions {
  Shading shading = Shading::smooth;         // default smooth
  ColorMode color_mode = ColorMode::colors;  // default: colors when the mesh has them
  Rgb8 base_color = kClayColor;              // default a light warm clay
  bool show_overlay = true;                  // default on (selection, retrieved regions)
  bool wireframe = false;                    // default off
  Rgb8 wire_color{70, 72, 80};               // default dark slate
  float wire_width = 0.9f;                   // pixels, default 0.9
  std::optional<glm::vec2> scalar_range;     // default: the scalar's min and max
  bool background = true;                    // default: draw the gradient first
  // Default on. Off when the caller cleared the depth of the whole framebuffer already: a
  // clear limited to the viewport is a drawn quad on llvmpipe, not a plain fill.
  bool clear_depth = true;
  // Default on: patches of faces that cannot show a pixel (outside the view, or all turned away
  // on a culled mesh) are left out of the draw call. The picture is the same; off draws all.
  bool cull_clusters = true;
};

// A rectangle of the bound framebuffer in OpenGL convention (x, y = lower left corner).
struct Viewport {
  int x = 0, y = 0, width = 1, height = 1;
  float aspect() const { return static_cast<float>(width) / static_cast<float>(height > 0 ? height : 1); }
};

struct PickResult {
  bool hit = false;
  int face = -1;                // triangle index into MeshData::triangles
  glm::vec3 barycentric{0.0f};  // weights of the triangle's three corners, in order
  glm::vec3 point{0.0f};        // the point in mesh coordinates (from the depth buffer)
};

// Meshes whose mean edge is shorter than this on the screen are lit per vertex (Renderer::draw).
inline constexpr float kVertexLightingEdgePixels = 8.0f;

class Renderer {
 public:
  Renderer();
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  Rgb8 background_top{238, 239, 242};     // default near-white grey
  Rgb8 background_bottom{196, 200, 208};  // default cool mid grey

  // The background's color at the given row of a picture `height` rows tall (row 0 = top).
  Rgb8 background_at(int row, int height) const;

  // Clears depth (if options.clear_depth; and, if options.background, paints the gradient) inside the viewport, then
  // draws the mesh. Leaves the bound framebuffer bound.
  void draw(const DrawableMesh& mesh, const OrbitCamera& camera, const Viewport& viewport, const DrawOptions& options);
  // The gradient over the viewport; `behind`: only where the depth buffer is still clear.
  void draw_background(const Viewport& viewport, bool behind = false);

  // What lies under pixel (x, y) of a width x height view (y down from the top edge), through
  // a one-pixel integer pass. Restores the previously bound framebuffer and viewport.
  PickResult pick(const DrawableMesh& mesh, const OrbitCamera& camera, int width, int height, int x, int y);

 private:
  // The mesh shader is compiled per combination of what a draw uses (shaders/mesh_vs.glsl says
  // why), on first use.
  struct MeshVariant {
    bool flat = false, overlay = false, wireframe = false, vertex_lighting = false;
    int color_mode = 0;  // 0 base, 1 vertex colors, 2 heat map, 3 face colors
  };
  GLuint mesh_program(const MeshVariant& variant);
  std::map<int, GLuint> mesh_programs_;
  GLuint background_program_ = 0, pick_program_ = 0;
  GLuint empty_vao_ = 0;
  GLuint pick_fbo_ = 0, pick_face_rb_ = 0, pick_bary_rb_ = 0, pick_depth_rb_ = 0;
  int pick_width_ = 0, pick_height_ = 0;
  void ensure_pick_target(int width, int height);
  void set_matrices(GLuint program, const OrbitCamera& camera, float aspect);
};

}  // namespace graft::render
