// CGAL's exact Surface_mesh_shortest_path (Xin-Wang), kept as the reference ExactSolver is checked
// against. The only translation unit of core/geodesic that includes CGAL (slow to compile, so kept
// narrow). CGAL crashes on isolated vertices and assumes one connected component, so the surface is
// split into components of usable faces, each its own CGAL mesh without isolated vertices, and each
// solved only when it holds a source.
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_shortest_path.h>

#include <limits>

#include "core/geodesic/geodesic.hpp"
#include "core/geodesic/mesh_topology.hpp"

namespace graft::geodesic {

namespace {
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using CgalMesh = CGAL::Surface_mesh<Kernel::Point_3>;
using Traits = CGAL::Surface_mesh_shortest_path_traits<Kernel, CgalMesh>;
using ShortestPath = CGAL::Surface_mesh_shortest_path<Traits>;
}  // namespace

struct ExactReferenceSolver::Impl {
  // A member, not in the anonymous namespace: see HeatSolver::Impl::FaceGeometry.
  struct Piece {
    CgalMesh mesh;
    std::vector<int> vertex;  // CGAL vertex index -> our vertex
  };

  int n = 0;
  std::vector<Piece> pieces;
  std::vector<int> piece_of;  // per vertex, -1 when on no face CGAL accepted
  std::vector<int> local_of;  // per vertex, its CGAL vertex index in that piece

  explicit Impl(const Surface& surface) : n(surface.num_vertices()) {
    detail::validate_faces(surface);
    const auto adjacency = detail::build_face_adjacency(surface);
    const auto components = detail::connected_components(surface, adjacency);
    std::vector<std::vector<int>> faces_of(components.count);
    for (int f = 0; f < surface.num_faces(); ++f)
      if (adjacency.usable[f]) faces_of[components.id[surface.faces[f][0]]].push_back(f);
    piece_of.assign(n, -1);
    local_of.assign(n, -1);
    for (int c = 0; c < components.count; ++c) {
      // Pass 1: which faces CGAL's halfedge structure accepts (non-manifold ones are refused).
      std::vector<int> accepted;
      {
        CgalMesh trial;
        std::vector<int> local(n, -1);
        for (int f : faces_of[c]) {
          std::array<CgalMesh::Vertex_index, 3> vs;
          for (int k = 0; k < 3; ++k) {
            const int v = surface.faces[f][k];
            if (local[v] < 0) {
              const auto& p = surface.vertices[v];
              local[v] = static_cast<int>(trial.add_vertex(Kernel::Point_3(p.x(), p.y(), p.z())));
            }
            vs[k] = CgalMesh::Vertex_index(local[v]);
          }
          if (trial.add_face(vs[0], vs[1], vs[2]) != CgalMesh::null_face()) accepted.push_back(f);
        }
      }
      if (accepted.empty()) continue;
      // Pass 2: only the vertices of accepted faces, so no vertex is isolated.
      Piece piece;
      const int id = static_cast<int>(pieces.size());
      for (int f : accepted)
        for (int v : surface.faces[f])
          if (piece_of[v] != id) {
            piece_of[v] = id;
            const auto& p = surface.vertices[v];
            local_of[v] = static_cast<int>(piece.mesh.add_vertex(Kernel::Point_3(p.x(), p.y(), p.z())));
            piece.vertex.push_back(v);
          }
      for (int f : accepted) {
        const Tri& t = surface.faces[f];
        piece.mesh.add_face(CgalMesh::Vertex_index(local_of[t[0]]), CgalMesh::Vertex_index(local_of[t[1]]),
                            CgalMesh::Vertex_index(local_of[t[2]]));
      }
      pieces.push_back(std::move(piece));
    }
  }

  std::vector<double> solve(const std::vector<int>& sources) const {
    detail::validate_sources(sources, n);
    std::vector<double> dist(n, std::numeric_limits<double>::infinity());
    std::vector<std::vector<CgalMesh::Vertex_index>> seeds(pieces.size());
    for (int s : sources) {
      dist[s] = 0.0;
      if (piece_of[s] >= 0) seeds[piece_of[s]].push_back(CgalMesh::Vertex_index(local_of[s]));
    }
    for (std::size_t i = 0; i < pieces.size(); ++i) {
      if (seeds[i].empty()) continue;
      ShortestPath paths(pieces[i].mesh);
      paths.add_source_points(seeds[i].begin(), seeds[i].end());
      paths.build_sequence_tree();
      for (std::size_t j = 0; j < pieces[i].vertex.size(); ++j) {
        const int v = pieces[i].vertex[j];
        if (dist[v] == 0.0) continue;
        const double d = paths.shortest_distance_to_source_points(CgalMesh::Vertex_index(static_cast<int>(j))).first;
        if (d >= 0.0) dist[v] = d;
      }
    }
    return dist;
  }
};

ExactReferenceSolver::ExactReferenceSolver(const Surface& surface) : impl_(std::make_unique<const Impl>(surface)) {}
ExactReferenceSolver::~ExactReferenceSolver() = default;
ExactReferenceSolver::ExactReferenceSolver(ExactReferenceSolver&&) noexcept = default;
ExactReferenceSolver& ExactReferenceSolver::operator=(ExactReferenceSolver&&) noexcept = default;

std::vector<double> ExactReferenceSolver::distance(const std::vector<int>& sources) const {
  return impl_->solve(sources);
}

}  // namespace graft::geodesic
