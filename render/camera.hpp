#pragma once
// An orbit camera: it looks at `target` from `distance` away, at angles yaw (around +Y) and
// pitch (up from the XZ plane). Y is up; the front view looks down -Z.
#include <glm/glm.hpp>
#include <optional>
#include <string>
#include <vector>

#include "render/mesh_data.hpp"

namespace graft::render {

enum class View { front, side, top, iso };

// "front" | "side" | "top" | "iso" -> View; throws InputError otherwise.
View parse_view(const std::string& name);

class OrbitCamera {
 public:
  glm::vec3 target{0.0f};             // the point looked at and orbited around (default origin)
  float distance = 3.0f;              // from eye to target, in scene units (default 3)
  float yaw = 0.0f;                   // radians around +Y; 0 = eye on +Z (default 0)
  float pitch = 0.0f;                 // radians, clamped to [-pi/2, pi/2] (default 0)
  float fov_y = glm::radians(35.0f);  // vertical field of view (default 35 degrees)
  float scene_radius = 1.0f;          // size of what is shown: sets near and far planes (default 1)

  // Centers on the box and backs off so that its bounding sphere fits the narrower field of
  // view of an image of the given aspect (width / height), with `margin` (1 = touching).
  void frame(const Bounds& bounds, float aspect = 1.0f, float margin = 1.2f);
  // Tighter: for the current yaw and pitch, centers the points' projection and comes as close
  // as the perspective allows with every point inside the picture (margin 1 = touching).
  void frame_points(const std::vector<glm::vec3>& points, float aspect = 1.0f, float margin = 1.2f);
  // Sets yaw and pitch to a standard view; keeps target and distance.
  void set_view(View view);

  // Rotates by angles in radians (dx: yaw, dy: pitch).
  void orbit(float dx, float dy);
  // Moves the target in the view plane by a screen offset in pixels of a viewport `height` tall.
  void pan(float dx_pixels, float dy_pixels, float viewport_height);
  // Multiplies the distance by factor (< 1 comes closer).
  void zoom(float factor);

  glm::vec3 eye() const;
  glm::vec3 up() const;
  glm::mat4 view_matrix() const;
  glm::mat4 projection_matrix(float aspect) const;
  float near_plane() const;
  float far_plane() const;
};

}  // namespace graft::render
