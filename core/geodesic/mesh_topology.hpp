#pragma once
// Connectivity the geodesic solvers share: validation, face-edge adjacency (orientation-agnostic,
// non-manifold edges allowed), vertex classification and connected components. Internal to
// core/geodesic.
#include <limits>
#include <vector>

#include "core/mesh/surface.hpp"

namespace graft::geodesic {
// What the solvers return for a vertex no source reaches.
inline constexpr double kInf = std::numeric_limits<double>::infinity();
}  // namespace graft::geodesic

namespace graft::geodesic::detail {

// Throws InputError naming the face whose vertex index is out of range.
void validate_faces(const Surface& surface);
// Throws InputError naming the source whose index is out of range.
void validate_sources(const std::vector<int>& sources, int num_vertices);

// A face is "usable" when its three vertex indices differ. Local edge k of face f runs from
// faces[f][k] to faces[f][(k+1)%3]; code(f, k) = 3f + k.
struct FaceAdjacency {
  // The faces on the other side of local edge k of face f: codes in
  // others[offset[3f+k] .. offset[3f+k+1]). Empty for boundary edges and unusable faces.
  std::vector<int> offset;
  std::vector<int> others;
  std::vector<char> usable;           // per face
  std::vector<char> boundary_vertex;  // per vertex: on a boundary or non-manifold edge, or on an
                                      // unusable face
  int begin(int f, int k) const { return offset[3 * f + k]; }
  int end(int f, int k) const { return offset[3 * f + k + 1]; }
};
FaceAdjacency build_face_adjacency(const Surface& surface);

// Component id per vertex (0..count-1) through usable faces; -1 for a vertex on no usable face.
struct Components {
  std::vector<int> id;
  int count = 0;
};
Components connected_components(const Surface& surface, const FaceAdjacency& adjacency);

}  // namespace graft::geodesic::detail
