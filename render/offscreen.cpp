#include "render/offscreen.hpp"

namespace graft::render {

OffscreenRenderer::OffscreenRenderer()
    : renderer_(std::make_unique<Renderer>()), target_(std::make_unique<RenderTarget>()) {}

OffscreenRenderer::~OffscreenRenderer() {
  try {
    context_.make_current();
  } catch (...) {
    // Without its context the GL objects cannot be deleted, and deleting them on another (or no)
    // context is undefined; they go with the context when it is destroyed.
    (void)target_.release();
    (void)renderer_.release();
    return;
  }
  target_.reset();
  renderer_.reset();
}

Image OffscreenRenderer::render(const DrawableMesh& mesh, const OrbitCamera& camera, int width, int height,
                                const DrawOptions& options, int samples) {
  context_.make_current();
  target_->resize(width, height, samples);
  target_->bind();
  renderer_->draw(mesh, camera, Viewport{0, 0, width, height}, options);
  return target_->read_image();
}

Image OffscreenRenderer::render(const DrawableMesh& mesh, const OffscreenSettings& settings) {
  return render(mesh, framed_camera(mesh, settings), settings.width, settings.height, settings.draw, settings.samples);
}

OrbitCamera framed_camera(const DrawableMesh& mesh, const OffscreenSettings& settings) {
  OrbitCamera camera;
  camera.set_view(settings.view);
  camera.frame_points(
      mesh.positions(),
      static_cast<float>(settings.width) / static_cast<float>(settings.height > 0 ? settings.height : 1),
      settings.margin);
  return camera;
}

Image render_offscreen(const MeshData& mesh, const OffscreenSettings& settings) {
  mesh.validate();
  OffscreenRenderer offscreen;
  const DrawableMesh drawable(mesh);
  return offscreen.render(drawable, settings);
}

}  // namespace graft::render
