#pragma once
// An offscreen framebuffer: multisampled color + depth, resolved into a plain color buffer
// that is read back as an Image. Needs a current OpenGL context for its whole life.
#include "render/gl.hpp"
#include "render/image.hpp"

namespace graft::render {

class RenderTarget {
 public:
  RenderTarget() = default;
  ~RenderTarget();
  RenderTarget(const RenderTarget&) = delete;
  RenderTarget& operator=(const RenderTarget&) = delete;

  // (Re)allocates for this size; samples is clamped to what the driver offers (0 or 1 = none).
  void resize(int width, int height, int samples = 4);
  // Binds the drawing framebuffer and sets the viewport to all of it.
  void bind() const;
  // Resolves the samples and reads the picture, first row at the top, alpha 255.
  Image read_image();

  int width() const { return width_; }
  int height() const { return height_; }
  int samples() const { return samples_; }
  GLuint framebuffer() const { return draw_fbo_; }  // the one bind() binds

 private:
  void release();
  GLuint draw_fbo_ = 0, resolve_fbo_ = 0;
  GLuint color_rb_ = 0, depth_rb_ = 0, resolve_rb_ = 0;
  int width_ = 0, height_ = 0, samples_ = 0;
};

}  // namespace graft::render
