#pragma once
// A copy of one viewport's picture, to show again while nothing in it changes: on llvmpipe a
// 100k-triangle view costs most of a frame, a copy of its pixels next to nothing (a same-format
// blit is a memory copy there). Needs a current OpenGL context for its whole life.
#include "render/gl.hpp"
#include "render/renderer.hpp"

namespace graft::render {

class ViewCache {
 public:
  ViewCache() = default;
  ~ViewCache();
  ViewCache(const ViewCache&) = delete;
  ViewCache& operator=(const ViewCache&) = delete;

  // Copies the viewport's pixels out of framebuffer `from` (0 = the window's).
  void store(GLuint from, const Viewport& viewport);
  // Copies them back into the same place of framebuffer `to`; false (and nothing drawn) when
  // nothing of that viewport's size is stored.
  bool restore(GLuint to, const Viewport& viewport) const;
  void drop() { stored_ = false; }
  bool stored() const { return stored_; }

 private:
  GLuint fbo_ = 0, color_ = 0;
  int width_ = 0, height_ = 0;
  bool stored_ = false;
};

}  // namespace graft::render
