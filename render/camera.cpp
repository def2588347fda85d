#include "render/camera.hpp"

#include <algorithm>
#include <cmath>
#include <glm/gtc/matrix_transform.hpp>

#include "core/util/error.hpp"

namespace graft::render {

View parse_view(const std::string& name) {
  if (name == "front") return View::front;
  if (name == "side") return View::side;
  if (name == "top") return View::top;
  if (name == "iso") return View::iso;
  throw InputError("unknown view '" + name + "' (expected front, side, top or iso)");
}

void OrbitCamera::frame(const Bounds& bounds, float aspect, float margin) {
  if (bounds.empty) {
    target = glm::vec3(0.0f);
    scene_radius = 1.0f;
  } else {
    target = bounds.center();
    scene_radius = std::max(bounds.radius(), 1e-6f);
  }
  const float half_y = 0.5f * fov_y;
  const float half_x = std::atan(std::tan(half_y) * std::max(aspect, 1e-3f));
  const float half = std::min(half_x, half_y);
  distance = margin * scene_radius / std::sin(half);
}

void OrbitCamera::frame_points(const std::vector<glm::vec3>& points, float aspect, float margin) {
  const Bounds bounds = bounds_of(points);
  frame(bounds, aspect, margin);  // target, radius, and the fallback distance
  if (bounds.empty) return;
  const glm::vec3 to_eye = glm::normalize(eye() - target);
  const glm::vec3 u = up();
  const glm::vec3 r = glm::cross(u, to_eye);
  glm::vec2 lo(1e30f), hi(-1e30f);
  for (const glm::vec3& p : points) {
    const glm::vec3 d = p - target;
    const glm::vec2 q(glm::dot(d, r), glm::dot(d, u));
    lo = glm::min(lo, q);
    hi = glm::max(hi, q);
  }
  const glm::vec2 mid = 0.5f * (lo + hi);
  target += mid.x * r + mid.y * u;
  const float tan_y = std::tan(0.5f * fov_y) / margin;
  const float tan_x = std::tan(0.5f * fov_y) * std::max(aspect, 1e-3f) / margin;
  float needed = 0.0f;
  for (const glm::vec3& p : points) {
    const glm::vec3 d = p - target;
    const float z = glm::dot(d, to_eye);  // toward the eye
    needed = std::max(needed, z + std::max(std::fabs(glm::dot(d, r)) / tan_x, std::fabs(glm::dot(d, u)) / tan_y));
  }
  scene_radius += glm::length(mid);  // everything is within this of the moved target
  distance = std::max(needed, 1e-3f * scene_radius);
}

void OrbitCamera::set_view(View view) {
  switch (view) {
    case View::front:
      yaw = 0.0f;
      pitch = 0.0f;
      break;
    case View::side:
      yaw = glm::radians(90.0f);
      pitch = 0.0f;
      break;
    case View::top:
      yaw = 0.0f;
      pitch = glm::radians(90.0f);
      break;
    case View::iso:
      yaw = glm::radians(45.0f);
      pitch = std::atan(1.0f / std::sqrt(2.0f));
      break;
  }
}

void OrbitCamera::orbit(float dx, float dy) {
  yaw += dx;
  pitch = std::clamp(pitch + dy, -glm::half_pi<float>(), glm::half_pi<float>());
}

void OrbitCamera::pan(float dx_pixels, float dy_pixels, float viewport_height) {
  const float units_per_pixel = 2.0f * distance * std::tan(0.5f * fov_y) / std::max(viewport_height, 1.0f);
  const glm::vec3 forward = glm::normalize(target - eye());
  const glm::vec3 right = glm::normalize(glm::cross(forward, up()));
  target += (-dx_pixels * right + dy_pixels * up()) * units_per_pixel;
}

void OrbitCamera::zoom(float factor) {
  distance = std::clamp(distance * factor, 1e-4f * scene_radius, 1e3f * scene_radius);
}

glm::vec3 OrbitCamera::eye() const {
  const glm::vec3 dir(std::cos(pitch) * std::sin(yaw), std::sin(pitch), std::cos(pitch) * std::cos(yaw));
  return target + distance * dir;
}

glm::vec3 OrbitCamera::up() const {
  // d(eye direction)/d(pitch): orthogonal to the view direction and defined at the poles too.
  return glm::vec3(-std::sin(pitch) * std::sin(yaw), std::cos(pitch), -std::sin(pitch) * std::cos(yaw));
}

glm::mat4 OrbitCamera::view_matrix() const { return glm::lookAt(eye(), target, up()); }

float OrbitCamera::near_plane() const { return std::max(distance - 2.0f * scene_radius, distance * 0.01f); }
float OrbitCamera::far_plane() const { return distance + 2.0f * scene_radius; }

glm::mat4 OrbitCamera::projection_matrix(float aspect) const {
  return glm::perspective(fov_y, std::max(aspect, 1e-3f), near_plane(), far_plane());
}

}  // namespace graft::render
