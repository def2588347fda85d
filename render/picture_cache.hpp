#pragma once
// Copies of parts of a frame, to show again while nothing in them changes: on llvmpipe a
// 100k-triangle view costs most of a frame and the UI a sixth of it, a copy of their pixels
// next to nothing (a same-format blit is a memory copy there). The parts keep their place: the
// copy is as large as the frame. Needs a current OpenGL context for its whole life.
#include <vector>

#include "render/gl.hpp"
#include "render/renderer.hpp"

namespace graft::render {

class PictureCache {
 public:
  PictureCache() = default;
  ~PictureCache();
  PictureCache(const PictureCache&) = delete;
  PictureCache& operator=(const PictureCache&) = delete;

  // Copies the rectangles out of framebuffer `from` (0 = the window's), a frame of the given size.
  void store(GLuint from, int frame_width, int frame_height, const std::vector<Viewport>& rects);
  // Copies them back into framebuffer `to`; false (and nothing drawn) unless exactly these
  // rectangles of a frame this size are stored.
  bool restore(GLuint to, int frame_width, int frame_height, const std::vector<Viewport>& rects) const;
  void drop() { stored_ = false; }

 private:
  GLuint fbo_ = 0, color_ = 0;
  int width_ = 0, height_ = 0;
  std::vector<Viewport> rects_;
  bool stored_ = false;
};

// The parts of a frame outside `inner`: up to four rectangles (left, right, below, above).
std::vector<Viewport> rects_around(const Viewport& inner, int frame_width, int frame_height);

}  // namespace graft::render
