#include "render/clusters.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <utility>

namespace graft::render {
namespace {

constexpr std::uint32_t kUnassigned = std::numeric_limits<std::uint32_t>::max();

// Spreads the low 10 bits of v so that two zero bits follow each one.
std::uint32_t spread_bits(std::uint32_t v) {
  v &= 0x3ffu;
  v = (v | (v << 16)) & 0x030000ffu;
  v = (v | (v << 8)) & 0x0300f00fu;
  v = (v | (v << 4)) & 0x030c30c3u;
  v = (v | (v << 2)) & 0x09249249u;
  return v;
}

// Faces sharing an edge, as compressed rows (offsets into `neighbors`).
struct FaceAdjacency {
  std::vector<std::uint32_t> offsets, neighbors;
};

FaceAdjacency face_adjacency(const std::vector<std::array<std::uint32_t, 3>>& triangles) {
  std::vector<std::pair<std::uint64_t, std::uint32_t>> edges;
  edges.reserve(triangles.size() * 3);
  for (std::size_t f = 0; f < triangles.size(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const std::uint32_t a = triangles[f][k], b = triangles[f][(k + 1) % 3];
      edges.emplace_back(std::uint64_t{std::min(a, b)} << 32 | std::max(a, b), static_cast<std::uint32_t>(f));
    }
  }
  std::sort(edges.begin(), edges.end());
  std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;  // (face, neighbour), both ways
  for (std::size_t i = 0; i < edges.size();) {
    std::size_t j = i;
    while (j < edges.size() && edges[j].first == edges[i].first) ++j;
    for (std::size_t p = i; p < j; ++p) {
      for (std::size_t q = i; q < j; ++q) {
        if (p != q && edges[p].second != edges[q].second) pairs.emplace_back(edges[p].second, edges[q].second);
      }
    }
    i = j;
  }
  std::sort(pairs.begin(), pairs.end());
  FaceAdjacency adjacency;
  adjacency.offsets.assign(triangles.size() + 1, 0);
  adjacency.neighbors.reserve(pairs.size());
  for (const auto& [face, neighbor] : pairs) {
    ++adjacency.offsets[face + 1];
    adjacency.neighbors.push_back(neighbor);
  }
  for (std::size_t f = 0; f < triangles.size(); ++f) adjacency.offsets[f + 1] += adjacency.offsets[f];
  return adjacency;
}

void fit_bounds(TriangleCluster& cluster, const std::vector<std::uint32_t>& faces,
                const std::vector<glm::vec3>& positions, const std::vector<std::array<std::uint32_t, 3>>& triangles,
                const std::vector<glm::vec3>& normals) {
  glm::vec3 lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
  glm::vec3 sum(0.0f);
  for (std::uint32_t f : faces) {
    for (std::uint32_t v : triangles[f]) {
      lo = glm::min(lo, positions[v]);
      hi = glm::max(hi, positions[v]);
    }
    sum += normals[f];
  }
  cluster.center = 0.5f * (lo + hi);
  float radius = 0.0f;
  for (std::uint32_t f : faces) {
    for (std::uint32_t v : triangles[f]) radius = std::max(radius, glm::length(positions[v] - cluster.center));
  }
  // A hair larger: the corners' own rounding must not decide a face's fate.
  cluster.radius = radius * 1.0001f + 1e-7f;
  const float length = glm::length(sum);
  cluster.cone_cos = -1.0f;  // no cone (degenerate faces only, or normals that cancel out)
  cluster.cone_sin = 0.0f;
  if (length > 1e-12f) {
    cluster.axis = sum / length;
    float lowest = 1.0f;
    for (std::uint32_t f : faces) {
      if (normals[f] != glm::vec3(0.0f)) lowest = std::min(lowest, glm::dot(normals[f], cluster.axis));
    }
    // Widened by about 0.06 degrees against the normals' rounding.
    cluster.cone_cos = std::min(lowest, 1.0f) - 1e-3f;
    cluster.cone_sin = std::sqrt(std::max(0.0f, 1.0f - cluster.cone_cos * cluster.cone_cos));
  }
}

}  // namespace

ClusterSet build_clusters(const std::vector<glm::vec3>& positions,
                          const std::vector<std::array<std::uint32_t, 3>>& triangles, int max_faces,
                          float max_angle_degrees) {
  const float seed_cos = std::cos(glm::radians(max_angle_degrees));
  ClusterSet set;
  const std::size_t face_count = triangles.size();
  if (face_count == 0) return set;
  max_faces = std::max(max_faces, 1);

  // Unit normals (zero for degenerate faces, which never cover a pixel) and Morton codes of the
  // face centers in the mesh's box.
  std::vector<glm::vec3> normals(face_count), centers(face_count);
  glm::vec3 lo(std::numeric_limits<float>::max()), hi(-std::numeric_limits<float>::max());
  for (std::size_t f = 0; f < face_count; ++f) {
    const glm::vec3 &a = positions[triangles[f][0]], &b = positions[triangles[f][1]], &c = positions[triangles[f][2]];
    const glm::vec3 n = glm::cross(b - a, c - a);
    const float length = glm::length(n);
    normals[f] = length > 0.0f && std::isfinite(length) ? n / length : glm::vec3(0.0f);
    centers[f] = (a + b + c) / 3.0f;
    lo = glm::min(lo, centers[f]);
    hi = glm::max(hi, centers[f]);
  }
  const glm::vec3 extent = glm::max(hi - lo, glm::vec3(1e-30f));
  std::vector<std::pair<std::uint32_t, std::uint32_t>> seeds(face_count);
  for (std::size_t f = 0; f < face_count; ++f) {
    const glm::vec3 q = glm::clamp((centers[f] - lo) / extent, 0.0f, 1.0f) * 1023.0f;
    const std::uint32_t code = spread_bits(static_cast<std::uint32_t>(q.x)) |
                               spread_bits(static_cast<std::uint32_t>(q.y)) << 1 |
                               spread_bits(static_cast<std::uint32_t>(q.z)) << 2;
    seeds[f] = {code, static_cast<std::uint32_t>(f)};
  }
  std::sort(seeds.begin(), seeds.end());

  const FaceAdjacency adjacency = face_adjacency(triangles);
  std::vector<std::uint32_t> cluster_of(face_count, kUnassigned);
  set.order.reserve(face_count);
  std::vector<std::uint32_t> faces;
  for (const auto& seed : seeds) {
    if (cluster_of[seed.second] != kUnassigned) continue;
    const auto id = static_cast<std::uint32_t>(set.clusters.size());
    // Breadth first from the seed over shared edges: a compact patch.
    faces.clear();
    faces.push_back(seed.second);
    cluster_of[seed.second] = id;
    glm::vec3 reference = normals[seed.second];
    for (std::size_t head = 0; head < faces.size() && faces.size() < static_cast<std::size_t>(max_faces); ++head) {
      const std::uint32_t f = faces[head];
      for (std::uint32_t i = adjacency.offsets[f]; i < adjacency.offsets[f + 1]; ++i) {
        const std::uint32_t g = adjacency.neighbors[i];
        if (cluster_of[g] != kUnassigned) continue;
        const bool degenerate = normals[g] == glm::vec3(0.0f);
        if (!degenerate && reference != glm::vec3(0.0f) && glm::dot(normals[g], reference) < seed_cos) continue;
        if (reference == glm::vec3(0.0f)) reference = normals[g];
        cluster_of[g] = id;
        faces.push_back(g);
        if (faces.size() == static_cast<std::size_t>(max_faces)) break;
      }
    }
    TriangleCluster cluster;
    cluster.first = static_cast<std::uint32_t>(set.order.size());
    cluster.count = static_cast<std::uint32_t>(faces.size());
    fit_bounds(cluster, faces, positions, triangles, normals);
    set.order.insert(set.order.end(), faces.begin(), faces.end());
    set.clusters.push_back(cluster);
  }
  return set;
}

std::array<glm::vec4, 6> frustum_planes(const glm::mat4& m) {
  // Rows of the matrix (glm is column major): a clip coordinate is row_i . (x, y, z, 1), and
  // the inside is -w <= x, y, z <= w.
  auto row = [&](int i) { return glm::vec4(m[0][i], m[1][i], m[2][i], m[3][i]); };
  std::array<glm::vec4, 6> planes = {row(3) + row(0), row(3) - row(0), row(3) + row(1),
                                     row(3) - row(1), row(3) + row(2), row(3) - row(2)};
  for (glm::vec4& p : planes) {
    const float length = glm::length(glm::vec3(p));
    if (length > 0.0f) p /= length;
  }
  return planes;
}

bool cluster_visible(const TriangleCluster& cluster, const std::array<glm::vec4, 6>& planes, const glm::vec3& eye,
                     bool cull_back) {
  for (const glm::vec4& p : planes) {
    if (glm::dot(glm::vec3(p), cluster.center) + p.w < -cluster.radius) return false;
  }
  if (!cull_back || cluster.cone_cos <= 0.0f) return true;
  // A face with normal n through a point q of the sphere is turned away when n . (eye - q) < 0.
  // With v = eye - center (length d), n . (eye - q) <= n . v + r, and over the cone
  // n . v <= d cos(phi - theta) (phi: the angle of v to the axis, theta: the cone's half angle).
  // So every face is turned away when cos(phi - theta) < -r / d, i.e. phi > 90 deg + theta + beta
  // with sin(beta) = r / d: cos(phi) < -sin(theta + beta), possible only if theta + beta < 90 deg.
  const glm::vec3 v = eye - cluster.center;
  const float d = glm::length(v);
  if (!(d > cluster.radius)) return true;
  const float sin_beta = cluster.radius / d, cos_beta = std::sqrt(1.0f - sin_beta * sin_beta);
  const float cos_sum = cluster.cone_cos * cos_beta - cluster.cone_sin * sin_beta;
  if (cos_sum <= 0.0f) return true;
  const float sin_sum = cluster.cone_sin * cos_beta + cluster.cone_cos * sin_beta;
  return !(glm::dot(cluster.axis, v) < -sin_sum * d);
}

std::vector<std::array<std::uint32_t, 2>> visible_face_runs(const ClusterSet& set, const glm::mat4& view_projection,
                                                            const glm::vec3& eye, bool cull_back) {
  const auto planes = frustum_planes(view_projection);
  std::vector<std::array<std::uint32_t, 2>> runs;
  for (const TriangleCluster& c : set.clusters) {
    if (!cluster_visible(c, planes, eye, cull_back)) continue;
    if (!runs.empty() && runs.back()[0] + runs.back()[1] == c.first) {
      runs.back()[1] += c.count;
    } else {
      runs.push_back({c.first, c.count});
    }
  }
  return runs;
}

}  // namespace graft::render
