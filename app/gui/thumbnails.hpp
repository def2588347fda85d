#pragma once
// Small offscreen pictures of meshes for the mesh list and the results browser, rendered once
// per key into OpenGL textures by the application's own renderer (needs its context current).
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "render/camera.hpp"
#include "render/gl.hpp"
#include "render/mesh_data.hpp"
#include "render/renderer.hpp"

namespace graft::gui {

class Thumbnails {
 public:
  explicit Thumbnails(int pixels = 96) : pixels_(pixels) {}
  ~Thumbnails();
  Thumbnails(const Thumbnails&) = delete;
  Thumbnails& operator=(const Thumbnails&) = delete;

  // The texture of `key`, or 0 while it is not rendered yet; a missing key is queued with the
  // function that builds its mesh data (called when it is rendered, on this thread).
  // `focus`: vertices to frame (with some of the surface around them); empty = the whole mesh.
  GLuint get(const std::string& key, std::function<render::MeshData()> make, std::vector<int> focus = {});
  // Renders at most `budget` queued thumbnails (< 0: all) from the view direction of `view`.
  // Returns how many were rendered. Leaves the framebuffer binding to the caller.
  int render_pending(render::Renderer& renderer, const render::OrbitCamera& view, int budget);
  bool pending() const { return !queue_.empty(); }
  // Forgets every picture whose key starts with `prefix` ("" = all).
  void drop(const std::string& prefix = "");
  int pixels() const { return pixels_; }

 private:
  struct Job {
    std::string key;
    std::function<render::MeshData()> make;
    std::vector<int> focus;
  };
  int pixels_;
  std::map<std::string, GLuint> textures_;
  std::vector<Job> queue_;
  GLuint fbo_ = 0, color_ = 0, depth_ = 0;
};

}  // namespace graft::gui
