#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/remesh.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>

#include <algorithm>
#include <iterator>
#include <string>
#include <utility>
#include <vector>

#include "core/synth/remesh.hpp"
#include "core/util/error.hpp"

namespace graft::synth {

namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using SurfaceMesh = CGAL::Surface_mesh<Point>;
namespace PMP = CGAL::Polygon_mesh_processing;

SurfaceMesh to_cgal(const Surface& surface) {
  SurfaceMesh mesh;
  mesh.reserve(surface.num_vertices(), 3 * surface.num_faces() / 2, surface.num_faces());
  std::vector<SurfaceMesh::Vertex_index> vertex;
  vertex.reserve(surface.vertices.size());
  for (const Vec3& p : surface.vertices) vertex.push_back(mesh.add_vertex(Point(p.x(), p.y(), p.z())));
  for (int f = 0; f < surface.num_faces(); ++f) {
    const Tri& t = surface.faces[f];
    if (mesh.add_face(vertex[t[0]], vertex[t[1]], vertex[t[2]]) == SurfaceMesh::null_face())
      throw InputError("synth remesh: face " + std::to_string(f) + " makes the surface non-manifold");
  }
  return mesh;
}

Surface from_cgal(SurfaceMesh& mesh) {
  mesh.collect_garbage();
  Surface out;
  out.vertices.reserve(mesh.number_of_vertices());
  for (auto v : mesh.vertices()) {
    const Point& p = mesh.point(v);
    out.vertices.emplace_back(p.x(), p.y(), p.z());
  }
  out.faces.reserve(mesh.number_of_faces());
  for (auto f : mesh.faces()) {
    Tri tri{};
    int k = 0;
    for (auto v : CGAL::vertices_around_face(mesh.halfedge(f), mesh)) tri[k++] = static_cast<int>(v.idx());
    out.faces.push_back(tri);
  }
  return out;
}

}  // namespace

Surface isotropic_remesh(const Surface& surface, double target_edge, int iterations) {
  SurfaceMesh mesh = to_cgal(surface);
  PMP::isotropic_remeshing(faces(mesh), target_edge, mesh,
                           CGAL::parameters::number_of_iterations(iterations).protect_constraints(false));
  return from_cgal(mesh);
}

namespace {

// Faces are added in order, so CGAL's face index is the Surface's face index.
std::vector<std::pair<SurfaceMesh::Face_index, SurfaceMesh::Face_index>> intersecting_pairs(const Surface& surface) {
  const SurfaceMesh mesh = to_cgal(surface);
  std::vector<std::pair<SurfaceMesh::Face_index, SurfaceMesh::Face_index>> pairs;
  PMP::self_intersections(faces(mesh), mesh, std::back_inserter(pairs));
  return pairs;
}

}  // namespace

int count_self_intersections(const Surface& surface) { return static_cast<int>(intersecting_pairs(surface).size()); }

std::vector<int> self_intersecting_faces(const Surface& surface) {
  std::vector<int> out;
  for (const auto& [f, g] : intersecting_pairs(surface)) {
    out.push_back(static_cast<int>(f.idx()));
    out.push_back(static_cast<int>(g.idx()));
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

}  // namespace graft::synth
