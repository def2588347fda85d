#pragma once
// Headless pictures: thumbnails, screenshots, `graft render`, screenshot tests.
#include <memory>

#include "render/image.hpp"
#include "render/offscreen_context.hpp"
#include "render/render_target.hpp"
#include "render/renderer.hpp"

namespace graft::render {

struct OffscreenSettings {
  int width = 800;        // pixels, default 800
  int height = 600;       // pixels, default 600
  View view = View::iso;  // default iso
  float margin = 1.2f;    // framing margin around the bounding sphere (1 = touching), default 1.2
  int samples = 4;        // multisampling, default 4 (0 = off)
  DrawOptions draw;       // shading, colors, overlay, wireframe
};

// Owns an OSMesa context, a Renderer and a RenderTarget: for many pictures in a row.
// The context is made current on construction; keep using it on the same thread.
class OffscreenRenderer {
 public:
  OffscreenRenderer();
  ~OffscreenRenderer();

  // Draws the mesh (created while this renderer's context is current) and reads it back.
  Image render(const DrawableMesh& mesh, const OrbitCamera& camera, int width, int height, const DrawOptions& options,
               int samples = 4);
  // Frames the mesh for the settings' view and size, then renders.
  Image render(const DrawableMesh& mesh, const OffscreenSettings& settings);

  OffscreenContext& context() { return context_; }
  Renderer& renderer() { return *renderer_; }
  RenderTarget& target() { return *target_; }

 private:
  OffscreenContext context_;  // first: destroyed last, after the GL objects below
  std::unique_ptr<Renderer> renderer_;
  std::unique_ptr<RenderTarget> target_;
};

// The camera `graft render` uses: the standard view, framed for width x height around the
// mesh's points.
OrbitCamera framed_camera(const DrawableMesh& mesh, const OffscreenSettings& settings);

// One picture of one mesh, with a context of its own (created and destroyed here).
// Throws InputError for an invalid mesh, std::runtime_error when OpenGL fails.
Image render_offscreen(const MeshData& mesh, const OffscreenSettings& settings = {});

}  // namespace graft::render
