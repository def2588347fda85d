#include "render/offscreen_context.hpp"

#include "render/gl.hpp"
// After glad: osmesa.h pulls in GL/gl.h, which glad's include guard then turns into a no-op.
#include <GL/osmesa.h>

#include <stdexcept>
#include <vector>

namespace graft::render {

namespace {
constexpr int kBufferSize = 16;  // the default framebuffer; real drawing goes to FBOs
}

struct OffscreenContext::Impl {
  OSMesaContext context = nullptr;
  std::vector<unsigned char> buffer =
      std::vector<unsigned char>(static_cast<std::size_t>(kBufferSize) * kBufferSize * 4);
};

OffscreenContext::OffscreenContext() : impl_(std::make_unique<Impl>()) {
  const int attributes[] = {OSMESA_FORMAT,
                            OSMESA_RGBA,
                            OSMESA_DEPTH_BITS,
                            24,
                            OSMESA_STENCIL_BITS,
                            8,
                            OSMESA_PROFILE,
                            OSMESA_CORE_PROFILE,
                            OSMESA_CONTEXT_MAJOR_VERSION,
                            3,
                            OSMESA_CONTEXT_MINOR_VERSION,
                            3,
                            0};
  impl_->context = OSMesaCreateContextAttribs(attributes, nullptr);
  if (!impl_->context) throw std::runtime_error("cannot create an OSMesa OpenGL 3.3 core context");
  make_current();
  load_gl(reinterpret_cast<GLADloadfunc>(OSMesaGetProcAddress), "OSMesa");
}

OffscreenContext::~OffscreenContext() {
  if (!impl_->context) return;
  // Unbind first: OSMesa frees the framebuffer it made for MakeCurrent only on unbinding.
  if (OSMesaGetCurrentContext() == impl_->context) OSMesaMakeCurrent(nullptr, nullptr, 0, 0, 0);
  OSMesaDestroyContext(impl_->context);
}

void OffscreenContext::make_current() {
  if (!OSMesaMakeCurrent(impl_->context, impl_->buffer.data(), GL_UNSIGNED_BYTE, kBufferSize, kBufferSize)) {
    throw std::runtime_error("cannot make the OSMesa context current");
  }
}

std::string OffscreenContext::description() const {
  auto str = [](GLenum name) {
    const auto* s = reinterpret_cast<const char*>(glGetString(name));
    return std::string(s ? s : "?");
  };
  return str(GL_VERSION) + " / " + str(GL_RENDERER);
}

}  // namespace graft::render
