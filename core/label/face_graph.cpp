#include "core/label/face_graph.hpp"

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace graft::label {

FaceGraph face_graph(const Surface& s) {
  FaceGraph g;
  const int nf = s.num_faces();
  g.adjacent.resize(nf);
  g.centroid.resize(nf);
  g.normal.resize(nf);
  g.area.resize(nf);
  for (int f = 0; f < nf; ++f) {
    const Vec3& a = s.vertices[s.faces[f][0]];
    const Vec3& b = s.vertices[s.faces[f][1]];
    const Vec3& c = s.vertices[s.faces[f][2]];
    const Vec3 n = (b - a).cross(c - a);
    const double len = n.norm();
    g.area[f] = 0.5 * len;
    g.normal[f] = len > 0 ? Vec3(n / len) : Vec3(0, 0, 1);
    g.centroid[f] = (a + b + c) / 3.0;
    g.total_area += g.area[f];
  }
  // Undirected edge (min, max vertex) -> the faces around it; only edges with exactly two
  // faces become arcs (boundary and non-manifold edges separate nothing).
  std::unordered_map<long long, std::array<int, 3>> edge_faces;  // {face0, face1, count}
  edge_faces.reserve(static_cast<std::size_t>(nf) * 2);
  const long long nv = s.num_vertices();
  for (int f = 0; f < nf; ++f) {
    for (int k = 0; k < 3; ++k) {
      const int u = s.faces[f][k], v = s.faces[f][(k + 1) % 3];
      const long long key = static_cast<long long>(std::min(u, v)) * nv + std::max(u, v);
      auto [it, fresh] = edge_faces.try_emplace(key, std::array<int, 3>{f, -1, 0});
      auto& e = it->second;
      if (!fresh && e[2] == 1) e[1] = f;
      ++e[2];
    }
  }
  std::vector<std::pair<long long, std::array<int, 3>>> edges(edge_faces.begin(), edge_faces.end());
  std::sort(edges.begin(), edges.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
  for (const auto& [key, e] : edges) {
    if (e[2] != 2) continue;
    const int u = static_cast<int>(key / nv), v = static_cast<int>(key % nv);
    const int f0 = e[0], f1 = e[1];
    g.arcs.push_back({f0, f1});
    g.length.push_back((s.vertices[u] - s.vertices[v]).norm());
    const double cosine = std::clamp(g.normal[f0].dot(g.normal[f1]), -1.0, 1.0);
    g.angle.push_back(std::acos(cosine));
    // Concave when the neighbour's centroid lies above this face's plane.
    g.concave.push_back(g.normal[f0].dot(g.centroid[f1] - g.centroid[f0]) > 0);
    g.adjacent[f0].push_back(f1);
    g.adjacent[f1].push_back(f0);
  }
  return g;
}

}  // namespace graft::label
