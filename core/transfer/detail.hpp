#pragma once
// Helpers shared by align.cpp and fuse.cpp; not part of the room's interface.
#include <memory>
#include <vector>

#include "core/mesh/mesh.hpp"
#include "core/transfer/align.hpp"

namespace graft::transfer::detail {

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
    std::vector<int> buf;      // -1 where unset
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

// Rings: edges from the boundary loop (BFS), -1 for unreachable vertices.
std::vector<int> rings_from(const Mesh& mesh, const std::vector<int>& loop);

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
