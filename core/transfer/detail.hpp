#pragma once
// Helpers shared by the room's steps (face sets, cut, patches, alignment, fusion); not part of
// its interface.
#include <algorithm>
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "core/mesh/mesh.hpp"
#include "core/transfer/align.hpp"

namespace graft::transfer::detail {

// A triangle's three halfedges, without a circulator.
inline std::array<TriMesh::HalfedgeHandle, 3> halfedges_of(const TriMesh& tri, int f) {
  const auto h0 = tri.halfedge_handle(TriMesh::FaceHandle(f));
  const auto h1 = tri.next_halfedge_handle(h0);
  return {h0, h1, tri.next_halfedge_handle(h1)};
}
// A triangle's vertices in fv_range order (the to-vertices of its halfedges from
// halfedge_handle on), without a circulator.
inline std::array<int, 3> face_vertices(const TriMesh& tri, int f) {
  const auto h = halfedges_of(tri, f);
  std::array<int, 3> v{tri.to_vertex_handle(h[0]).idx(), tri.to_vertex_handle(h[1]).idx(),
                       tri.to_vertex_handle(h[2]).idx()};
  return v;
}
// Ascending, each once. Long lists of indices that are dense in their range (a face set's
// faces) are sorted through a bit per index of the range.
inline void sort_unique(std::vector<int>& v) {
  if (std::is_sorted(v.begin(), v.end())) {
    v.erase(std::unique(v.begin(), v.end()), v.end());
    return;
  }
  const auto [lo_it, hi_it] = std::minmax_element(v.begin(), v.end());
  const int lo = *lo_it;
  const std::size_t words = (static_cast<std::size_t>(*hi_it - lo) >> 6) + 1;
  if (v.size() < 64 || lo < 0 || words > 2 * v.size()) {
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
    return;
  }
  thread_local std::vector<std::uint64_t> bits;
  bits.assign(words, 0);
  for (int x : v) bits[static_cast<std::size_t>(x - lo) >> 6] |= std::uint64_t{1} << ((x - lo) & 63);
  v.clear();
  for (std::size_t w = 0; w < words; ++w) {
    for (std::uint64_t b = bits[w]; b != 0; b &= b - 1) {
      v.push_back(lo + static_cast<int>(w * 64) + __builtin_ctzll(b));
    }
  }
}

inline Vec3 point(const TriMesh& tri, int v) {
  const auto& p = tri.point(TriMesh::VertexHandle(v));
  return {p[0], p[1], p[2]};
}

// A triangle's area and centroid, from its vertices (in face_vertices order).
inline void triangle_area_centroid(const TriMesh& tri, const std::array<int, 3>& v, double& area, Vec3& centroid) {
  const Vec3 p[3] = {point(tri, v[0]), point(tri, v[1]), point(tri, v[2])};
  area = 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).norm();
  centroid = (p[0] + p[1] + p[2]) / 3.0;
}

// An int per mesh element, -1 where unset (values set are >= 0). The storage stays with the thread between calls and
// only the entries set are reset, so a call costs what it touches, not the mesh size.
class Scratch {
 public:
  explicit Scratch(std::size_t n) {
    auto& pool = free_list();
    if (pool.empty()) pool.push_back(std::make_unique<Storage>());
    s_ = std::move(pool.back());
    pool.pop_back();
    if (s_->buf.size() < n) {
      s_->buf.resize(n, -1);
      s_->touched.reset(new int[n]);  // written before read: no need to clear
    }
  }
  Scratch(const Scratch&) = delete;
  Scratch& operator=(const Scratch&) = delete;
  ~Scratch() {
    for (std::size_t k = 0; k < count_; ++k) s_->buf[s_->touched[k]] = -1;
    free_list().push_back(std::move(s_));
  }
  int operator[](int i) const { return s_->buf[i]; }
  void set(int i, int v) {
    int& x = s_->buf[i];
    if (x < 0 && v >= 0) s_->touched[count_++] = i;  // each entry listed once while set
    x = v;
  }

 private:
  struct Storage {
    std::vector<int> buf;            // -1 where unset
    std::unique_ptr<int[]> touched;  // the entries set (the first `count_`), room for every entry
  };
  static std::vector<std::unique_ptr<Storage>>& free_list() {
    thread_local std::vector<std::unique_ptr<Storage>> pool;
    return pool;
  }
  std::unique_ptr<Storage> s_;
  std::size_t count_ = 0;
};

// Makes the border between the faces marked `in` and the others manifold and simple: faces
// around a vertex where `in` forms several fans, and ears (a face with two edges on the border),
// are moved into `in` (grow) or out of it (!grow); unmarked pieces other than the largest of
// each connected component of the mesh are absorbed into `in`. Repeats until stable.
// Visits only the neighbourhood of the marked faces (`members`: every marked face, each once,
// any order; on return, the marked faces ascending).
void clean_face_set(const Mesh& mesh, std::vector<char>& in, bool grow);
void clean_face_set(const Mesh& mesh, std::vector<char>& in, std::vector<int>& members, bool grow);

// The marked faces as their own mesh (labels kept), with the map to the original vertices.
Mesh sub_mesh(const Mesh& mesh, const std::vector<int>& faces, std::vector<int>* source);

// Components of a face set, two faces joined when they share an edge.
// Components ordered by their first face, each ascending.
std::vector<std::vector<int>> face_components(const Mesh& mesh, const std::vector<char>& in);
// With `component`: per face of `faces` sorted (ascending, each once), the index of its component.
std::vector<std::vector<int>> face_components(const Mesh& mesh, const std::vector<int>& faces,
                                              std::vector<int>* component = nullptr);

// Multi-source Dijkstra along edges: distance and the index (into `sources`) of the nearest.
void edge_dijkstra(const Mesh& mesh, const std::vector<int>& sources, std::vector<double>& dist,
                   std::vector<int>& nearest, double limit);

// The kept part of a cut, numbered as OpenMesh's garbage collection numbers a mesh after the
// removed faces are deleted: kept face / edge -> input face / edge, input vertex -> kept (-1).
struct KeptNumbering {
  std::vector<int> faces;
  std::vector<int> edges;
  std::vector<int> vertex;
};
KeptNumbering kept_numbering(const Cut& cut);
// Garbage-collection order of n elements less the `deleted` ones (ascending): the first deleted
// slot takes the last kept element, and so on. New index -> old index.
std::vector<int> compaction(int n, const std::vector<int>& deleted);
// The new index of the kept element `old` in that order.
int compacted_index(int n, const std::vector<int>& deleted, int old);

}  // namespace graft::transfer::detail
