// Cluster culling (render/clusters.hpp): every face that can be seen is kept, for many views;
// and it does leave out a good share of what cannot be seen.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>

#include "core/synth/shapes.hpp"
#include "render/camera.hpp"
#include "render/clusters.hpp"
#include "render/mesh_data.hpp"

namespace graft::render {
namespace {

MeshData torus(int nu, int nv) { return mesh_data_from(synth::bumpy_torus(nu, nv)); }

// Whether a face shows on the screen, decided per face: some corner inside the view volume
// (conservatively: not all three beyond the same plane) and, if `cull_back`, the eye in front
// of its plane.
bool face_may_show(const MeshData& m, std::size_t f, const std::array<glm::vec4, 6>& planes, const glm::vec3& eye,
                   bool cull_back) {
  const auto& t = m.triangles[f];
  const glm::vec3 &a = m.positions[t[0]], &b = m.positions[t[1]], &c = m.positions[t[2]];
  for (const glm::vec4& p : planes) {
    auto out = [&](const glm::vec3& q) { return glm::dot(glm::vec3(p), q) + p.w < 0.0f; };
    if (out(a) && out(b) && out(c)) return false;
  }
  if (!cull_back) return true;
  return glm::dot(glm::cross(b - a, c - a), eye - a) > 0.0f;
}

struct Counts {
  std::size_t drawn = 0, needed = 0, missed = 0;
};

Counts check_view(const MeshData& m, const ClusterSet& set, const OrbitCamera& camera, float aspect, bool cull_back) {
  const glm::mat4 view_projection = camera.projection_matrix(aspect) * camera.view_matrix();
  const auto runs = visible_face_runs(set, view_projection, camera.eye(), cull_back);
  std::vector<bool> drawn(m.triangles.size(), false);
  Counts counts;
  for (const auto& [first, count] : runs) {
    for (std::uint32_t i = first; i < first + count; ++i) drawn[set.order[i]] = true;
    counts.drawn += count;
  }
  const auto planes = frustum_planes(view_projection);
  for (std::size_t f = 0; f < m.triangles.size(); ++f) {
    if (!face_may_show(m, f, planes, camera.eye(), cull_back)) continue;
    ++counts.needed;
    if (!drawn[f]) ++counts.missed;
  }
  return counts;
}

TEST(RenderClusters, EveryFaceIsInExactlyOneClusterOfBoundedSize) {
  const MeshData m = torus(60, 40);
  const ClusterSet set = build_clusters(m.positions, m.triangles, 100);
  ASSERT_EQ(set.order.size(), m.triangles.size());
  std::vector<std::uint32_t> sorted = set.order;
  std::sort(sorted.begin(), sorted.end());
  for (std::size_t i = 0; i < sorted.size(); ++i) ASSERT_EQ(sorted[i], i);
  std::uint32_t next = 0;
  for (const auto& c : set.clusters) {
    EXPECT_EQ(c.first, next);
    EXPECT_GE(c.count, 1u);
    EXPECT_LE(c.count, 100u);
    next += c.count;
    // The sphere holds the corners and the cone the normals.
    for (std::uint32_t i = c.first; i < c.first + c.count; ++i) {
      const auto& t = m.triangles[set.order[i]];
      for (std::uint32_t v : t) EXPECT_LE(glm::length(m.positions[v] - c.center), c.radius);
      const glm::vec3 n =
          glm::normalize(glm::cross(m.positions[t[1]] - m.positions[t[0]], m.positions[t[2]] - m.positions[t[0]]));
      EXPECT_GE(glm::dot(n, c.axis), c.cone_cos);
    }
  }
  EXPECT_EQ(next, m.triangles.size());
  // Patches, not single faces (this coarse torus turns 9 degrees a row, so they stay small).
  EXPECT_LT(set.clusters.size(), m.triangles.size() / 10);
}

TEST(RenderClusters, NoFaceThatCanShowIsLeftOutFromAnyView) {
  const MeshData m = torus(120, 80);
  const ClusterSet set = build_clusters(m.positions, m.triangles);
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> angle(-3.14159f, 3.14159f), unit(0.0f, 1.0f);
  std::size_t drawn = 0, total = 0, needed = 0;
  for (int k = 0; k < 200; ++k) {
    OrbitCamera camera;
    camera.frame(bounds_of(m.positions), 1.6f);
    camera.yaw = angle(rng);
    camera.pitch = 0.5f * angle(rng);
    // From far away to close up (parts of the mesh outside the view) and inside the hole.
    camera.zoom(0.15f + 1.2f * unit(rng));
    camera.target += glm::vec3(unit(rng) - 0.5f, 0.3f * (unit(rng) - 0.5f), unit(rng) - 0.5f);
    for (bool cull_back : {true, false}) {
      const Counts c = check_view(m, set, camera, 1.6f, cull_back);
      ASSERT_EQ(c.missed, 0u) << "view " << k << (cull_back ? " (culled)" : " (two-sided)");
      if (cull_back) {
        drawn += c.drawn;
        needed += c.needed;
        total += m.triangles.size();
      }
    }
  }
  const double kept = static_cast<double>(drawn) / static_cast<double>(total);
  const double least = static_cast<double>(needed) / static_cast<double>(total);
  std::printf("faces drawn: %.3f of all (%.3f can show), 200 views of %zu faces, %zu clusters\n", kept, least,
              m.triangles.size(), set.clusters.size());
  // About half of a closed surface faces away; the cones must catch a good part of that.
  EXPECT_LT(kept, least + 0.6 * (1.0 - least));
}

TEST(RenderClusters, OpenAndDegenerateMeshesStayConservative) {
  // A flat square, two-sided (open): nothing is culled by facing, from either side.
  MeshData m;
  const int n = 30;
  for (int i = 0; i <= n; ++i) {
    for (int j = 0; j <= n; ++j) m.positions.emplace_back(i / float(n), j / float(n), 0.0f);
  }
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const auto a = static_cast<std::uint32_t>(i * (n + 1) + j);
      m.triangles.push_back({a, a + static_cast<std::uint32_t>(n + 1), a + 1});
      m.triangles.push_back({a + 1, a + static_cast<std::uint32_t>(n + 1), a + static_cast<std::uint32_t>(n + 2)});
    }
  }
  m.triangles.push_back({0, 1, 2});  // degenerate: three collinear corners
  const ClusterSet set = build_clusters(m.positions, m.triangles);
  ASSERT_EQ(set.order.size(), m.triangles.size());
  for (float yaw : {0.0f, 3.14159f}) {
    OrbitCamera camera;
    camera.frame(bounds_of(m.positions), 1.0f);
    camera.yaw = yaw;
    const Counts c = check_view(m, set, camera, 1.0f, false);
    EXPECT_EQ(c.missed, 0u);
    EXPECT_EQ(c.drawn, m.triangles.size());
  }
  // The square faces +Z: from behind with back faces culled, nothing is drawn.
  OrbitCamera behind;
  behind.frame(bounds_of(m.positions), 1.0f);
  behind.yaw = 3.14159f;
  const auto runs = visible_face_runs(set, behind.projection_matrix(1.0f) * behind.view_matrix(), behind.eye(), true);
  std::size_t drawn = 0;
  for (const auto& r : runs) drawn += r[1];
  EXPECT_EQ(drawn, 0u) << "a degenerate face shows nothing, so it does not keep its cluster";
  EXPECT_TRUE(build_clusters({}, {}).clusters.empty());
}

}  // namespace
}  // namespace graft::render
