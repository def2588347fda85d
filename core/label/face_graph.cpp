#include "core/label/face_graph.hpp"

#include <algorithm>
#include <cmath>

#include "core/mesh/adjacency.hpp"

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
  // Only edges with exactly two faces become arcs (boundary and non-manifold edges separate
  // nothing); arcs in edge order.
  const EdgeCorners edges = edge_corners(s.faces, s.num_vertices());
  for (int e = 0; e < static_cast<int>(edges.ends.size()); ++e) {
    const Csr::Row corners = edges.corners[e];
    if (corners.size() != 2) continue;
    const int u = edges.ends[e][0], v = edges.ends[e][1];
    const int f0 = corners.begin()[0] / 3, f1 = corners.begin()[1] / 3;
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

double crease_weight(double angle, bool concave) { return concave ? std::exp(-angle / 0.35) : 1.0; }

}  // namespace graft::label
