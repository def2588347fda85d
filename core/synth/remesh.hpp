#pragma once
// CGAL's Polygon_mesh_processing behind plain arrays: the only translation unit of core/synth
// that includes CGAL (a CGAL unit is slow to compile, so it stays narrow).
#include <vector>

#include "core/mesh/surface.hpp"

namespace graft::synth {

// CGAL::Polygon_mesh_processing::isotropic_remeshing of a closed manifold surface towards
// edges of `target_edge` (splits, collapses, flips, tangential relaxation with projection onto
// the input). Deterministic: the same input gives the same output. Throws InputError if the
// input is not a valid polygon mesh.
Surface isotropic_remesh(const Surface& surface, double target_edge, int iterations);

// Number of pairs of faces that intersect other than along their shared edge or vertex
// (CGAL::Polygon_mesh_processing::self_intersections).
int count_self_intersections(const Surface& surface);
// The faces that take part in those pairs, sorted, each once.
std::vector<int> self_intersecting_faces(const Surface& surface);

}  // namespace graft::synth
