#pragma once
// Triangle clusters for skipping whole patches of a mesh before OpenGL sees them.
//
// On llvmpipe (headless runs, CI, machines without a GPU) most of a big mesh's frame is spent
// per triangle on the CPU: vertex shading, assembly and setup run even for the back faces that
// culling then throws away. Faces are grouped into small, compact patches of similar normals;
// each patch keeps a bounding sphere and a cone that holds its normals. A patch whose every face
// is turned away from the eye, or whose sphere lies outside the view, is left out of the draw
// call. The test is conservative: every face that can show a single pixel is drawn, so the
// picture is exactly the one of drawing everything. (Written here because no packaged library
// does it: meshoptimizer, which has such cones, is not in Debian 12.)
#include <array>
#include <cstdint>
#include <glm/glm.hpp>
#include <vector>

namespace graft::render {

struct TriangleCluster {
  std::uint32_t first = 0;  // position of its first face in ClusterSet::order
  std::uint32_t count = 0;  // its faces
  glm::vec3 center{0.0f};   // bounding sphere
  float radius = 0.0f;
  glm::vec3 axis{0.0f, 0.0f, 1.0f};        // unit; every face normal is within `cone_angle` of it
  float cone_sin = 1.0f, cone_cos = 0.0f;  // of the cone's half angle; cone_cos <= 0: no cone
};

struct ClusterSet {
  std::vector<std::uint32_t> order;  // face indices, cluster by cluster
  std::vector<TriangleCluster> clusters;
};

// Groups the faces into patches of at most `max_faces` faces whose normals stay within
// `max_angle_degrees` of the patch's first face (grown over shared edges from seeds taken in
// Morton order of the face centers). Deterministic. Degenerate faces join any patch.
ClusterSet build_clusters(const std::vector<glm::vec3>& positions,
                          const std::vector<std::array<std::uint32_t, 3>>& triangles, int max_faces = 256,
                          float max_angle_degrees = 20.0f);

// Whether any face of the cluster can be seen: inside the view volume of `view_projection`
// (clip = view_projection * position) and, when `cull_back` (faces counter-clockwise from
// outside, back faces culled), turned towards `eye`. Conservative (false only when certain).
bool cluster_visible(const TriangleCluster& cluster, const std::array<glm::vec4, 6>& planes, const glm::vec3& eye,
                     bool cull_back);

// The six planes (a, b, c, d; inside where a x + b y + c z + d >= 0) of the view volume.
std::array<glm::vec4, 6> frustum_planes(const glm::mat4& view_projection);

// Runs of visible clusters, as (first face in `order`, face count), neighbouring runs merged.
std::vector<std::array<std::uint32_t, 2>> visible_face_runs(const ClusterSet& set, const glm::mat4& view_projection,
                                                            const glm::vec3& eye, bool cull_back);

}  // namespace graft::render
