#include "app/gui/thumbnails.hpp"

#include <algorithm>
#include <exception>

#include "render/drawable_mesh.hpp"

namespace graft::gui {

Thumbnails::~Thumbnails() {
  drop();
  if (fbo_) glDeleteFramebuffers(1, &fbo_);
  if (color_) glDeleteTextures(1, &color_);
  if (depth_) glDeleteRenderbuffers(1, &depth_);
}

GLuint Thumbnails::get(const std::string& key, std::function<render::MeshData()> make, std::vector<int> focus) {
  if (const auto it = textures_.find(key); it != textures_.end()) return it->second;
  const bool queued = std::any_of(queue_.begin(), queue_.end(), [&](const Job& j) { return j.key == key; });
  if (!queued) queue_.push_back({key, std::move(make), std::move(focus)});
  return 0;
}

int Thumbnails::render_pending(render::Renderer& renderer, const render::OrbitCamera& view, int budget) {
  if (queue_.empty() || budget == 0) return 0;
  if (!fbo_) {
    glGenFramebuffers(1, &fbo_);
    glGenRenderbuffers(1, &depth_);
    glBindRenderbuffer(GL_RENDERBUFFER, depth_);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT24, pixels_, pixels_);
  }
  int done = 0;
  while (!queue_.empty() && (budget < 0 || done < budget)) {
    Job job = std::move(queue_.front());
    queue_.erase(queue_.begin());
    GLuint texture = 0;
    glGenTextures(1, &texture);
    glBindTexture(GL_TEXTURE_2D, texture);
    glTexImage2D(GL_TEXTURE_2D, 0, GL_RGBA8, pixels_, pixels_, 0, GL_RGBA, GL_UNSIGNED_BYTE, nullptr);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_TEXTURE_2D, texture, 0);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_);
    try {
      const render::DrawableMesh mesh(job.make());
      render::OrbitCamera camera = view;
      std::vector<glm::vec3> framed;
      for (int v : job.focus) {
        if (v >= 0 && static_cast<std::size_t>(v) < mesh.positions().size())
          framed.push_back(mesh.positions()[static_cast<std::size_t>(v)]);
      }
      if (framed.empty()) {
        camera.frame_points(mesh.positions(), 1.0f, 1.1f);
      } else {
        camera.frame_points(framed, 1.0f, 2.5f);  // the region and what surrounds it
      }
      render::Viewport vp;
      vp.width = vp.height = pixels_;
      render::DrawOptions options;
      options.color_mode = render::ColorMode::colors;
      renderer.draw(mesh, camera, vp, options);
    } catch (const std::exception&) {
      // A mesh that cannot be drawn gets a plain tile: the list still shows its name.
      glClearColor(0.8f, 0.8f, 0.8f, 1.0f);
      glClear(GL_COLOR_BUFFER_BIT);
    }
    textures_[job.key] = texture;
    ++done;
  }
  glBindTexture(GL_TEXTURE_2D, 0);
  return done;
}

void Thumbnails::drop(const std::string& prefix) {
  for (auto it = textures_.begin(); it != textures_.end();) {
    if (it->first.compare(0, prefix.size(), prefix) == 0) {
      glDeleteTextures(1, &it->second);
      it = textures_.erase(it);
    } else {
      ++it;
    }
  }
  queue_.erase(std::remove_if(queue_.begin(), queue_.end(),
                              [&](const Job& j) { return j.key.compare(0, prefix.size(), prefix) == 0; }),
               queue_.end());
}

}  // namespace graft::gui
