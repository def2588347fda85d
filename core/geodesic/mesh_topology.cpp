#include "core/geodesic/mesh_topology.hpp"

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <string>

#include "core/mesh/adjacency.hpp"
#include "core/util/error.hpp"

namespace graft::geodesic::detail {

void validate_faces(const Surface& surface) {
  const int n = surface.num_vertices();
  for (int f = 0; f < surface.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int v = surface.faces[f][k];
      if (v < 0 || v >= n)
        throw InputError("geodesic: face " + std::to_string(f) + " has vertex index " + std::to_string(v) +
                         " out of range (the surface has " + std::to_string(n) + " vertices)");
    }
}

void validate_sources(const std::vector<int>& sources, int num_vertices) {
  for (std::size_t i = 0; i < sources.size(); ++i)
    if (sources[i] < 0 || sources[i] >= num_vertices)
      throw InputError("geodesic: source " + std::to_string(i) + " is vertex " + std::to_string(sources[i]) +
                       ", out of range (the surface has " + std::to_string(num_vertices) + " vertices)");
}

FaceAdjacency build_face_adjacency(const Surface& surface) {
  const int nf = surface.num_faces();
  FaceAdjacency adj;
  adj.usable.assign(nf, 0);
  adj.boundary_vertex.assign(surface.num_vertices(), 0);
  for (int f = 0; f < nf; ++f) {
    const Tri& t = surface.faces[f];
    if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0]) {
      for (int v : t) adj.boundary_vertex[v] = 1;
    } else {
      adj.usable[f] = 1;
    }
  }
  // Per local edge, the other corners on its edge (edge_corners leaves out the unusable faces).
  const EdgeCorners edges = edge_corners(surface.faces, surface.num_vertices());
  std::vector<int> count(3 * static_cast<std::size_t>(nf), 0);
  for (int e = 0; e < static_cast<int>(edges.ends.size()); ++e) {
    const Csr::Row corners = edges.corners[e];
    if (corners.size() != 2) {
      adj.boundary_vertex[edges.ends[e][0]] = 1;
      adj.boundary_vertex[edges.ends[e][1]] = 1;
    }
    for (int c : corners) count[c] = corners.size() - 1;
  }
  adj.offset.assign(3 * static_cast<std::size_t>(nf) + 1, 0);
  for (std::size_t c = 0; c < count.size(); ++c) adj.offset[c + 1] = adj.offset[c] + count[c];
  adj.others.resize(adj.offset.back());
  std::vector<int> fill(adj.offset.begin(), adj.offset.end() - 1);
  for (int e = 0; e < static_cast<int>(edges.ends.size()); ++e) {
    const Csr::Row corners = edges.corners[e];
    for (int a : corners) {
      for (int b : corners) {
        if (a != b) adj.others[fill[a]++] = b;
      }
    }
  }
  return adj;
}

Components connected_components(const Surface& surface, const FaceAdjacency& adjacency) {
  VertexComponents v = vertex_components(surface.faces, surface.num_vertices(), &adjacency.usable);
  Components c;
  c.id = std::move(v.id);
  c.count = v.count;
  return c;
}

}  // namespace graft::geodesic::detail
