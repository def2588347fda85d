#pragma once
// Zero set of a scalar field sampled on a regular grid, extracted by marching tetrahedra.
//
// Written by hand because Debian 12's CGAL 5.5 has no grid isosurfacer (Isosurfacing_3 arrived
// in CGAL 6.0), and its implicit meshers (Surface_mesher, Mesh_3) start from random points and
// refine a Delaunay triangulation: slower here and liable to miss thin limbs. Each grid cube is
// split into the six tetrahedra of the Freudenthal (Kuhn) triangulation, which agree across
// cube faces, and a grid value of exactly zero counts as positive, so the piecewise-linear zero
// set is always a closed 2-manifold without self-intersections.
#include <functional>

#include "core/mesh/surface.hpp"

namespace graft::synth {

struct Grid {
  Vec3 origin = Vec3::Zero();  // position of node (0, 0, 0)
  double spacing = 0.01;       // node spacing in mesh units
  int nx = 0, ny = 0, nz = 0;  // node counts per axis
};

// The surface {f = 0} with faces oriented outward (f < 0 is inside). f must be positive on
// the grid's outer layer of nodes for the surface to be closed.
Surface marching_tetrahedra(const Grid& grid, const std::function<double(const Vec3&)>& f);

}  // namespace graft::synth
