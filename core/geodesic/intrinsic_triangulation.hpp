#pragma once
// An intrinsic triangulation: the input's vertices, triangles given by vertex triples and edge
// lengths only, so that edges may be flipped to make it Delaunay (Bobenko-Springborn; Sharp,
// Soliman and Crane 2019) without moving the surface. Internal to core/geodesic.
#include <array>
#include <vector>

#include "core/geodesic/mesh_topology.hpp"
#include "core/mesh/surface.hpp"

namespace graft::geodesic::detail {

struct IntrinsicTriangulation {
  struct Face {
    std::array<int, 3> v;       // vertex ids
    std::array<double, 3> len;  // len[k]: length of the edge v[k] -> v[k+1]
    std::array<int, 3> twin;    // 3g + kk of the opposite side of edge k, or -1 (not flippable)
  };
  std::vector<Face> faces;  // the input's usable faces
  int flips = 0;

  // Builds from the usable faces of `surface`; an edge is flippable when exactly two
  // consistently oriented faces share it.
  IntrinsicTriangulation(const Surface& surface, const FaceAdjacency& adjacency);
  // Flips non-Delaunay edges until every flippable edge is Delaunay (or a flip budget of ten
  // times the edge count runs out, which only pathological inputs reach).
  void make_delaunay();
};

// Twice the area of a triangle with these side lengths (0 when they violate the triangle
// inequality), by Kahan's stable Heron formula.
double twice_area(double a, double b, double c);

}  // namespace graft::geodesic::detail
