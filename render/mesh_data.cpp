#include "render/mesh_data.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <string>

#include "core/mesh/surface.hpp"
#include "core/util/error.hpp"

namespace graft::render {

void MeshData::validate() const {
  const std::size_t n = positions.size();
  auto check = [&](std::size_t size, std::size_t expected, const char* what) {
    if (size != 0 && size != expected) {
      throw InputError(std::string("render mesh: ") + what + " has " + std::to_string(size) + " entries, expected " +
                       std::to_string(expected));
    }
  };
  check(normals.size(), n, "normals");
  check(vertex_colors.size(), n, "vertex_colors");
  check(overlay.size(), n, "overlay");
  check(scalar.size(), n, "scalar");
  check(face_colors.size(), triangles.size(), "face_colors");
  for (std::size_t f = 0; f < triangles.size(); ++f) {
    for (std::uint32_t v : triangles[f]) {
      if (v >= n) {
        throw InputError("render mesh: triangle " + std::to_string(f) + " uses vertex " + std::to_string(v) + " of " +
                         std::to_string(n));
      }
    }
  }
}

Bounds bounds_of(const std::vector<glm::vec3>& positions) {
  Bounds b;
  for (const glm::vec3& p : positions) {
    if (b.empty) {
      b.lo = b.hi = p;
      b.empty = false;
    } else {
      b.lo = glm::min(b.lo, p);
      b.hi = glm::max(b.hi, p);
    }
  }
  if (!b.empty) {
    float r2 = 0.0f;
    for (const glm::vec3& p : positions) r2 = std::max(r2, glm::dot(p - b.center(), p - b.center()));
    b.sphere_radius = std::sqrt(r2);
  }
  return b;
}

std::vector<glm::vec3> vertex_normals(const std::vector<glm::vec3>& positions,
                                      const std::vector<std::array<std::uint32_t, 3>>& triangles) {
  std::vector<glm::vec3> normals(positions.size(), glm::vec3(0.0f));
  for (const auto& t : triangles) {
    const glm::vec3 n = glm::cross(positions[t[1]] - positions[t[0]], positions[t[2]] - positions[t[0]]);
    for (std::uint32_t v : t) normals[v] += n;  // |n| = 2 * area: area weighting for free
  }
  for (glm::vec3& n : normals) {
    const float len = glm::length(n);
    n = len > 0.0f ? n / len : glm::vec3(0.0f, 0.0f, 1.0f);
  }
  return normals;
}

MeshData mesh_data_from(const Surface& surface) {
  MeshData data;
  data.positions.reserve(surface.vertices.size());
  for (const Vec3& v : surface.vertices) {
    data.positions.emplace_back(static_cast<float>(v.x()), static_cast<float>(v.y()), static_cast<float>(v.z()));
  }
  data.triangles.reserve(surface.faces.size());
  for (const Tri& f : surface.faces) {
    data.triangles.push_back(
        {static_cast<std::uint32_t>(f[0]), static_cast<std::uint32_t>(f[1]), static_cast<std::uint32_t>(f[2])});
  }
  return data;
}

std::vector<Rgb8> vertex_colors_from_faces(std::size_t vertex_count,
                                           const std::vector<std::array<std::uint32_t, 3>>& triangles,
                                           const std::vector<Rgb8>& face_colors) {
  std::vector<std::map<Rgb8, int>> votes(vertex_count);
  for (std::size_t f = 0; f < triangles.size() && f < face_colors.size(); ++f) {
    for (std::uint32_t v : triangles[f]) {
      if (v < vertex_count) ++votes[v][face_colors[f]];
    }
  }
  std::vector<Rgb8> colors(vertex_count, Rgb8{200, 200, 200});
  for (std::size_t v = 0; v < vertex_count; ++v) {
    int best = 0;
    for (const auto& [color, count] : votes[v]) {
      if (count > best) {
        best = count;
        colors[v] = color;
      }
    }
  }
  return colors;
}

}  // namespace graft::render
