// The cut: the selection's faces removed, its holes and their loops, the kept numbering.
#include "core/transfer/align.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <queue>
#include <string>
#include <unordered_map>

#include "core/mesh/topology.hpp"
#include "core/transfer/detail.hpp"
#include "core/util/error.hpp"

namespace graft::transfer {

namespace detail {

std::vector<int> compaction(int n, const std::vector<int>& deleted) {
  const int nk = n - static_cast<int>(deleted.size());
  std::vector<int> out(nk);
  std::iota(out.begin(), out.end(), 0);
  // OpenMesh's garbage collection: the first deleted slot takes the last kept element, and so on.
  auto d_back = deleted.rbegin();
  int last = n - 1;
  for (int slot : deleted) {
    if (slot >= nk) break;
    while (d_back != deleted.rend() && *d_back == last) {
      ++d_back;
      --last;
    }
    out[slot] = last--;
  }
  return out;
}

int compacted_index(int n, const std::vector<int>& deleted, int old) {
  const int nk = n - static_cast<int>(deleted.size());
  if (old < nk) return old;
  // Kept elements above `old`, counted from the back, pick the deleted slot below nk.
  const auto above = deleted.end() - std::upper_bound(deleted.begin(), deleted.end(), old);
  const int rank = (n - 1 - old) - static_cast<int>(above);
  return deleted[rank];
}

KeptNumbering kept_numbering(const Cut& cut) {
  const Mesh& input = *cut.input;
  const TriMesh& tri = input.tri();
  KeptNumbering k;
  k.faces = compaction(input.num_faces(), cut.removed_faces);
  k.edges = compaction(static_cast<int>(tri.n_edges()), cut.removed_edges);
  k.vertex.assign(input.num_vertices(), -1);
  for (int v = 0; v < static_cast<int>(cut.source.size()); ++v) k.vertex[cut.source[v]] = v;
  return k;
}

}  // namespace detail

Mesh kept_mesh(const Cut& cut) {
  const Mesh& input = *cut.input;
  const TriMesh& tri = input.tri();
  const auto k = detail::kept_numbering(cut);
  Surface s;
  s.vertices.reserve(cut.source.size());
  for (int v : cut.source) s.vertices.push_back(detail::point(tri, v));
  s.faces.reserve(k.faces.size());
  Labels labels;
  labels.names = input.label_names();
  for (int f : k.faces) {
    Tri t{};
    int j = 0;
    for (auto vh : tri.fv_range(TriMesh::FaceHandle(f))) t[j++] = k.vertex[vh.idx()];
    s.faces.push_back(t);
    if (input.has_labels()) labels.face.push_back(input.face_label(f));
  }
  Mesh out = Mesh::from_surface(s, input.origin);
  if (input.has_labels()) out.set_labels(labels);
  return out;
}

// The cut's passes (pieces, boundary loops, removed vertices), marked below, share the per-face and
// per-vertex marks and number everything as OpenMesh's garbage collection would.
// NOLINTNEXTLINE(readability-function-size): see above.
Cut cut_selection(const Mesh& input, const std::vector<int>& selection) {
  const TriMesh& tri = input.tri();
  if (selection.empty()) throw InputError(input.origin + ": the selection is empty");
  for (int v : selection) {
    if (v < 0 || v >= input.num_vertices()) {
      throw InputError(input.origin + ": selected vertex " + std::to_string(v) + " does not exist");
    }
  }
  Cut cut;
  cut.input = &input;
  std::vector<char>& gone = cut.removed;
  gone.assign(tri.n_faces(), 0);
  std::vector<int> members;
  for (int v : selection) {
    for (auto fh : tri.vf_range(TriMesh::VertexHandle(v))) {
      if (!gone[fh.idx()]) {
        gone[fh.idx()] = 1;
        members.push_back(fh.idx());
      }
    }
  }
  detail::clean_face_set(input, gone, members, /*grow=*/true);
  if (members.empty()) throw InputError(input.origin + ": the selection removes no face");
  // Removed pieces (edge-connected). Every piece must border a kept face: a part needs a rim to
  // be attached to (a piece with no kept face beside it is a whole connected component).
  // `members` is ascending: piece_of[i] is the piece of members[i].
  std::vector<int> piece_of;
  const auto pieces = detail::face_components(input, members, &piece_of);
  auto piece_of_face = [&](int f) {
    const auto it = std::lower_bound(members.begin(), members.end(), f);
    return it != members.end() && *it == f ? piece_of[it - members.begin()] : -1;
  };
  const int m = static_cast<int>(members.size());
  // Boundary halfedges of the kept part: a removed face's halfedges with a kept face opposite.
  // The kept part numbers vertices, edges and faces as OpenMesh's garbage collection after
  // deleting the removed faces would (the loops start where a scan over its halfedges would).
  std::vector<int> dead_edges;
  std::vector<int> rim;  // boundary halfedges (input indices)
  std::vector<int> rim_piece_count(pieces.size(), 0);
  for (int i = 0; i < m; ++i) {
    const int f = members[i];
    for (auto heh : detail::halfedges_of(tri, f)) {
      const auto g = tri.opposite_face_handle(heh);
      if (g.is_valid() && gone[g.idx()]) {
        if (g.idx() < f) dead_edges.push_back(tri.edge_handle(heh).idx());
      } else {
        rim.push_back(heh.idx());
        rim_piece_count[piece_of[i]]++;
      }
    }
  }
  detail::sort_unique(dead_edges);
  // Removed vertices: those of removed faces not on a kept edge. The same pass refuses a
  // selection touching the open border (first such vertex in face order) and sums each piece's
  // area and centroid (its faces ascending).
  std::vector<int> dead_vertices;
  std::vector<double> piece_area(pieces.size(), 0.0);
  std::vector<Vec3> piece_centroid(pieces.size(), Vec3::Zero());
  {
    detail::Scratch mark(tri.n_vertices());
    for (int h : rim) mark.set(tri.from_vertex_handle(TriMesh::HalfedgeHandle(h)).idx(), 1);
    for (int i = 0; i < m; ++i) {
      const int f = members[i];
      const auto fv = detail::face_vertices(tri, f);
      for (int v : fv) {
        if (tri.is_boundary(TriMesh::VertexHandle(v))) {
          throw InputError(input.origin + ": the selection touches the mesh boundary at vertex " + std::to_string(v) +
                           "; the hole would merge with it (select away from open borders)");
        }
        if (mark[v] >= 0) continue;
        mark.set(v, 0);
        dead_vertices.push_back(v);
      }
      double a;
      Vec3 c;
      detail::triangle_area_centroid(tri, fv, a, c);
      piece_area[piece_of[i]] += a;
      piece_centroid[piece_of[i]] += a * c;
    }
    detail::sort_unique(dead_vertices);
  }
  for (int p = 0; p < static_cast<int>(pieces.size()); ++p) {
    if (rim_piece_count[p] > 0) continue;
    throw InputError(input.origin +
                     (static_cast<int>(pieces[p].size()) == input.num_faces()
                          ? std::string(": the selection covers the whole mesh")
                          : ": the selection covers a whole connected component") +
                     "; there is no rim left to attach the new part to");
  }
  cut.removed_faces = members;
  cut.removed_edges = dead_edges;
  cut.source = detail::compaction(input.num_vertices(), dead_vertices);
  const int nv = input.num_vertices(), ne = static_cast<int>(tri.n_edges());
  auto kept_vertex = [&](int v) { return detail::compacted_index(nv, dead_vertices, v); };
  auto kept_halfedge = [&](int h) { return 2 * detail::compacted_index(ne, dead_edges, h / 2) + (h & 1); };
  std::vector<std::pair<int, int>> order;  // (kept halfedge, input halfedge)
  for (int h : rim) order.emplace_back(kept_halfedge(h), h);
  std::sort(order.begin(), order.end());
  std::unordered_map<int, char> seen;
  seen.reserve(rim.size());
  // The next boundary halfedge after h: out of to(h), removed face on it, kept face opposite.
  auto next_rim = [&](TriMesh::HalfedgeHandle h) -> TriMesh::HalfedgeHandle {
    const auto v = tri.to_vertex_handle(h);
    for (auto g : tri.voh_range(v)) {
      const auto fg = tri.face_handle(g), fo = tri.opposite_face_handle(g);
      if (fg.is_valid() && gone[fg.idx()] && fo.is_valid() && !gone[fo.idx()]) return g;
    }
    return TriMesh::HalfedgeHandle();
  };
  std::vector<int> hole_of_piece(pieces.size(), -1);
  for (const auto& [kh, start] : order) {
    if (seen.count(start)) continue;
    std::vector<int> loop;
    auto h = TriMesh::HalfedgeHandle(start);
    do {
      seen.emplace(h.idx(), 1);
      loop.push_back(kept_vertex(tri.from_vertex_handle(h).idx()));
      h = next_rim(h);
    } while (h.is_valid() && h.idx() != start && !seen.count(h.idx()));
    const auto vh = TriMesh::VertexHandle(cut.source[loop[0]]);
    int piece = -1;
    for (auto fh : tri.vf_range(vh)) {
      if (gone[fh.idx()]) piece = piece_of_face(fh.idx());
    }
    if (piece < 0) continue;
    if (hole_of_piece[piece] >= 0) {
      // Edge-connected pieces meeting at a vertex would have been merged by the cleaning; this
      // is a selection that is not a disk (a band around a handle).
      throw InputError(input.origin + ": a connected component of the selection (near vertex " +
                       std::to_string(vh.idx()) +
                       ") leaves a hole with several boundary loops; select disk-like regions");
    }
    hole_of_piece[piece] = static_cast<int>(cut.holes.size());
    Hole hole;
    hole.loop = std::move(loop);
    hole.faces = pieces[piece];
    hole.area = piece_area[piece];
    hole.centroid = piece_centroid[piece];
    if (hole.area > 0) hole.centroid /= hole.area;
    cut.holes.push_back(std::move(hole));
  }
  // Pieces touching each other only through a vertex share a loop: merge their faces.
  for (int p = 0; p < static_cast<int>(pieces.size()); ++p) {
    if (hole_of_piece[p] >= 0) continue;
    // Find the hole whose loop borders this piece.
    for (int f : pieces[p]) {
      for (auto vh : tri.fv_range(TriMesh::FaceHandle(f))) {
        for (auto fh : tri.vf_range(vh)) {
          const int q = gone[fh.idx()] ? piece_of_face(fh.idx()) : -1;
          if (q >= 0 && hole_of_piece[q] >= 0 && hole_of_piece[p] < 0) {
            hole_of_piece[p] = hole_of_piece[q];
            Hole& h = cut.holes[hole_of_piece[q]];
            for (int g : pieces[p]) h.faces.push_back(g);
          }
        }
      }
    }
  }
  if (cut.holes.empty()) throw InputError(input.origin + ": the selection removes no face");
  return cut;
}

}  // namespace graft::transfer
