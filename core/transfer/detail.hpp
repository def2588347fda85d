#pragma once
// Helpers shared by align.cpp and fuse.cpp; not part of the room's interface.
#include <vector>

#include "core/mesh/mesh.hpp"

namespace graft::transfer::detail {

// Makes the border between the faces marked `in` and the others manifold and simple: faces
// around a vertex where `in` forms several fans, and ears (a face with two edges on the border),
// are moved into `in` (grow) or out of it (!grow); unmarked pieces other than the largest of
// each connected component of the mesh are absorbed into `in`. Repeats until stable.
void clean_face_set(const Mesh& mesh, std::vector<char>& in, bool grow);

// The marked faces as their own mesh (labels kept), with the map to the original vertices.
Mesh sub_mesh(const Mesh& mesh, const std::vector<int>& faces, std::vector<int>* source);

// Components of a face set, two faces joined when they share an edge.
std::vector<std::vector<int>> face_components(const Mesh& mesh, const std::vector<char>& in);

// Multi-source Dijkstra along edges: distance and the index (into `sources`) of the nearest.
void edge_dijkstra(const Mesh& mesh, const std::vector<int>& sources, std::vector<double>& dist,
                   std::vector<int>& nearest, double limit);

// Rings: edges from the boundary loop (BFS), -1 for unreachable vertices.
std::vector<int> rings_from(const Mesh& mesh, const std::vector<int>& loop);

}  // namespace graft::transfer::detail
