#pragma once
// A headless OpenGL 3.3 core context through OSMesa (llvmpipe): no display, no GPU needed.
// Rendering goes to framebuffer objects (RenderTarget); the OSMesa buffer itself stays tiny.
#include <memory>
#include <string>

namespace graft::render {

class OffscreenContext {
 public:
  // Creates the context, makes it current on this thread and loads glad through
  // OSMesaGetProcAddress. Throws std::runtime_error when OSMesa refuses.
  OffscreenContext();
  ~OffscreenContext();
  OffscreenContext(const OffscreenContext&) = delete;
  OffscreenContext& operator=(const OffscreenContext&) = delete;

  void make_current();
  // e.g. "4.5 (Core Profile) Mesa 22.3.6 / llvmpipe"
  std::string description() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace graft::render
