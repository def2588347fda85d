#include "render/picture_cache.hpp"

#include <algorithm>

namespace graft::render {
namespace {

bool same(const std::vector<Viewport>& a, const std::vector<Viewport>& b) {
  return std::equal(a.begin(), a.end(), b.begin(), b.end(), [](const Viewport& p, const Viewport& q) {
    return p.x == q.x && p.y == q.y && p.width == q.width && p.height == q.height;
  });
}

void blit(GLuint from, GLuint to, const std::vector<Viewport>& rects) {
  GLint previous = 0;
  glGetIntegerv(GL_FRAMEBUFFER_BINDING, &previous);
  glBindFramebuffer(GL_READ_FRAMEBUFFER, from);
  glBindFramebuffer(GL_DRAW_FRAMEBUFFER, to);
  for (const Viewport& r : rects) {
    glBlitFramebuffer(r.x, r.y, r.x + r.width, r.y + r.height, r.x, r.y, r.x + r.width, r.y + r.height,
                      GL_COLOR_BUFFER_BIT, GL_NEAREST);
  }
  glBindFramebuffer(GL_FRAMEBUFFER, static_cast<GLuint>(previous));
}

}  // namespace

PictureCache::~PictureCache() {
  if (fbo_) glDeleteFramebuffers(1, &fbo_);
  if (color_) glDeleteRenderbuffers(1, &color_);
}

void PictureCache::store(GLuint from, int frame_width, int frame_height, const std::vector<Viewport>& rects) {
  if (!fbo_) {
    glGenFramebuffers(1, &fbo_);
    glGenRenderbuffers(1, &color_);
  }
  if (frame_width != width_ || frame_height != height_) {
    GLint previous = 0;
    glGetIntegerv(GL_FRAMEBUFFER_BINDING, &previous);
    glBindRenderbuffer(GL_RENDERBUFFER, color_);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA8, frame_width, frame_height);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, color_);
    glBindFramebuffer(GL_FRAMEBUFFER, static_cast<GLuint>(previous));
    width_ = frame_width;
    height_ = frame_height;
  }
  blit(from, fbo_, rects);
  rects_ = rects;
  stored_ = true;
  check_gl("PictureCache::store");
}

bool PictureCache::restore(GLuint to, int frame_width, int frame_height, const std::vector<Viewport>& rects) const {
  if (!stored_ || frame_width != width_ || frame_height != height_ || !same(rects, rects_)) return false;
  blit(fbo_, to, rects);
  check_gl("PictureCache::restore");
  return true;
}

std::vector<Viewport> rects_around(const Viewport& inner, int frame_width, int frame_height) {
  std::vector<Viewport> out;
  const int x0 = std::clamp(inner.x, 0, frame_width), x1 = std::clamp(inner.x + inner.width, 0, frame_width);
  const int y0 = std::clamp(inner.y, 0, frame_height), y1 = std::clamp(inner.y + inner.height, 0, frame_height);
  auto add = [&](int x, int y, int w, int h) {
    if (w > 0 && h > 0) out.push_back({x, y, w, h});
  };
  add(0, 0, x0, frame_height);                 // left
  add(x1, 0, frame_width - x1, frame_height);  // right
  add(x0, 0, x1 - x0, y0);                     // below
  add(x0, y1, x1 - x0, frame_height - y1);     // above
  return out;
}

}  // namespace graft::render
