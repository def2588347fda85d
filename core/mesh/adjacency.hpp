#pragma once
// Connectivity of a triangle list (the faces of a Surface, or any Tri array), built once in flat
// arrays: the faces around each vertex, each vertex's neighbours, every edge with the faces on
// it, and connected components. OpenMesh answers these on a Mesh; the code that works on plain
// arrays (geodesics, labeling, the generator, the fusion's joined surface) takes them from here.
// Nothing here needs the faces to be manifold or consistently oriented.
#include <array>
#include <vector>

#include "core/mesh/surface.hpp"

namespace graft {

// Rows of ints in one array: row r holds items[first[r]] .. items[first[r + 1] - 1].
struct Csr {
  std::vector<int> first{0};
  std::vector<int> items;

  struct Row {
    const int* b;
    const int* e;
    const int* begin() const { return b; }
    const int* end() const { return e; }
    int size() const { return static_cast<int>(e - b); }
  };
  int rows() const { return static_cast<int>(first.size()) - 1; }
  Row operator[](int r) const { return {items.data() + first[r], items.data() + first[r + 1]}; }
};

// The faces around each vertex, ascending.
Csr vertex_faces(const std::vector<Tri>& faces, int num_vertices);

// Each vertex's neighbours (the other corners of its faces), each once, in the order they are
// first met walking the faces in order and each face's corners from the vertex onward.
Csr vertex_neighbours(const std::vector<Tri>& faces, int num_vertices);

// Every undirected edge once, ascending by (lower end, higher end), with the face corners on it:
// code 3f + k is face f's edge from faces[f][k] to faces[f][(k + 1) % 3]. Faces with a repeated
// vertex have no edges here. An edge with one corner is a boundary edge, with three or more a
// non-manifold one.
struct EdgeCorners {
  std::vector<std::array<int, 2>> ends;  // (lower, higher) vertex
  Csr corners;                           // per edge, ascending codes
};
EdgeCorners edge_corners(const std::vector<Tri>& faces, int num_vertices);

// Union-find with path halving; `unite` keeps the root of its second argument.
class DisjointSets {
 public:
  explicit DisjointSets(int n);
  int find(int x);
  void unite(int a, int b);

 private:
  std::vector<int> parent_;
};

// Vertices joined by the faces' edges: an id per vertex (0..count-1, numbered in the order of each
// component's smallest vertex), -1 for a vertex on no face. With `use`, only the faces marked in it.
struct VertexComponents {
  std::vector<int> id;
  int count = 0;
};
VertexComponents vertex_components(const std::vector<Tri>& faces, int num_vertices,
                                   const std::vector<char>* use = nullptr);

}  // namespace graft
