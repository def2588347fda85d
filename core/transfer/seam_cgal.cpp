#include "core/transfer/seam_cgal.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/fair.h>
#include <CGAL/Polygon_mesh_processing/remesh.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Surface_mesh.h>

#include <limits>
#include <string>

#include "core/util/error.hpp"

namespace graft::transfer {

namespace {
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using SurfaceMesh = CGAL::Surface_mesh<Kernel::Point_3>;
using FaceIndex = SurfaceMesh::Face_index;
using VertexIndex = SurfaceMesh::Vertex_index;
namespace PMP = CGAL::Polygon_mesh_processing;

SurfaceMesh to_cgal(const Surface& s) {
  SurfaceMesh sm;
  sm.reserve(s.num_vertices(), 3 * s.num_faces() / 2, s.num_faces());
  for (const Vec3& p : s.vertices) sm.add_vertex(Kernel::Point_3(p.x(), p.y(), p.z()));
  for (int f = 0; f < s.num_faces(); ++f) {
    const Tri& t = s.faces[f];
    if (sm.add_face(VertexIndex(t[0]), VertexIndex(t[1]), VertexIndex(t[2])) == SurfaceMesh::null_face()) {
      throw InputError("seam re-meshing: face " + std::to_string(f) + " makes the fused mesh non-manifold");
    }
  }
  return sm;
}

Vec3 centroid(const SurfaceMesh& sm, FaceIndex f) {
  Vec3 c = Vec3::Zero();
  for (VertexIndex v : sm.vertices_around_face(sm.halfedge(f))) {
    const auto& p = sm.point(v);
    c += Vec3(p.x(), p.y(), p.z());
  }
  return c / 3.0;
}
}  // namespace

int remesh_seam(Surface& surface, std::vector<int>& face_label, const std::vector<char>& band,
                const SeamRemeshOptions& options) {
  SurfaceMesh sm = to_cgal(surface);
  auto patch = sm.add_property_map<FaceIndex, int>("f:patch", 0).first;
  auto label = sm.add_property_map<FaceIndex, int>("f:label", -1).first;
  std::vector<FaceIndex> faces;
  std::vector<Vec3> old_centroid;
  std::vector<int> old_label;
  for (FaceIndex f : sm.faces()) {
    label[f] = face_label[f.idx()];
    if (!band[f.idx()]) continue;
    patch[f] = 1;
    faces.push_back(f);
    old_centroid.push_back(centroid(sm, f));
    old_label.push_back(face_label[f.idx()]);
  }
  if (faces.empty()) return 0;
  // The patch map keeps the band's border in place and tells which faces are the band's after
  // the re-meshing (CGAL gives new faces their neighbour's patch id).
  PMP::isotropic_remeshing(faces, options.edge_length, sm,
                           CGAL::parameters::number_of_iterations(options.iterations).face_patch_map(patch));
  int faired = 0;
  if (options.fair) {
    std::vector<VertexIndex> inner;
    for (VertexIndex v : sm.vertices()) {
      if (sm.is_removed(v) || sm.is_border(v)) continue;
      bool all = true, any = false;
      for (FaceIndex f : sm.faces_around_target(sm.halfedge(v))) {
        if (f == SurfaceMesh::null_face()) continue;
        any = true;
        all = all && patch[f] == 1;
      }
      if (any && all) inner.push_back(v);
    }
    if (!inner.empty() && PMP::fair(sm, inner)) faired = static_cast<int>(inner.size());
  }
  // New faces: inside the band, and beside border edges the re-meshing split (those keep the
  // outside's patch id but no label yet).
  for (FaceIndex f : sm.faces()) {
    if (patch[f] != 1 && label[f] >= 0) continue;
    const Vec3 c = centroid(sm, f);
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < old_centroid.size(); ++k) {
      const double d = (old_centroid[k] - c).squaredNorm();
      if (d < best) {
        best = d;
        label[f] = old_label[k];
      }
    }
  }
  sm.collect_garbage();
  Surface out;
  out.vertices.reserve(sm.number_of_vertices());
  for (VertexIndex v : sm.vertices()) {
    const auto& p = sm.point(v);
    out.vertices.emplace_back(p.x(), p.y(), p.z());
  }
  face_label.clear();
  for (FaceIndex f : sm.faces()) {
    Tri t{};
    int k = 0;
    for (VertexIndex v : sm.vertices_around_face(sm.halfedge(f))) t[k++] = static_cast<int>(v.idx());
    out.faces.push_back(t);
    face_label.push_back(label[f]);
  }
  surface = std::move(out);
  return faired;
}

int count_self_intersections(const Surface& surface) {
  const SurfaceMesh sm = to_cgal(surface);
  std::vector<std::pair<FaceIndex, FaceIndex>> pairs;
  PMP::self_intersections(sm.faces(), sm, std::back_inserter(pairs));
  return static_cast<int>(pairs.size());
}

}  // namespace graft::transfer
