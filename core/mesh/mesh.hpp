#pragma once
// The editable mesh: an OpenMesh triangle mesh (connectivity, positions) plus face labels
// carried as an OpenMesh face property, so that labels follow the faces through every edit.
#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include <string>
#include <vector>

#include "core/mesh/surface.hpp"

namespace graft {

struct MeshTraits : public OpenMesh::DefaultTraits {
  using Point = OpenMesh::Vec3d;
  using Normal = OpenMesh::Vec3d;
  VertexAttributes(OpenMesh::Attributes::Status | OpenMesh::Attributes::Normal);
  FaceAttributes(OpenMesh::Attributes::Status | OpenMesh::Attributes::Normal);
  EdgeAttributes(OpenMesh::Attributes::Status);
  HalfedgeAttributes(OpenMesh::Attributes::PrevHalfedge);
};
using TriMesh = OpenMesh::TriMesh_ArrayKernelT<MeshTraits>;

// Label names and one label per face. An unlabeled mesh has no names and an empty `face`.
struct Labels {
  std::vector<std::string> names;  // label index -> name, as written in the file
  std::vector<int> face;           // face index -> label index, or kNone

  static constexpr int kNone = -1;
  bool empty() const { return names.empty(); }
  // Index of a label by name, case-insensitively (`lowerArm` == `lowerarm`), or kNone.
  int find(const std::string& name) const;
};

// Lower-cased label name: the key by which labels are matched across a database.
std::string label_key(const std::string& name);

class Mesh {
 public:
  Mesh();
  Mesh(const Mesh& other);
  Mesh& operator=(const Mesh& other);
  Mesh(Mesh&&) noexcept = default;
  Mesh& operator=(Mesh&&) noexcept = default;

  // Builds from arrays. Throws InputError naming the face for out-of-range indices, and the
  // edge for non-manifold connectivity. `origin` names the source in messages.
  static Mesh from_surface(const Surface& surface, const std::string& origin = "mesh");

  TriMesh& tri() { return tri_; }
  const TriMesh& tri() const { return tri_; }
  int num_vertices() const { return static_cast<int>(tri_.n_vertices()); }
  int num_faces() const { return static_cast<int>(tri_.n_faces()); }

  Surface to_surface() const;

  bool has_labels() const { return !label_names_.empty(); }
  const std::vector<std::string>& label_names() const { return label_names_; }
  int face_label(int face) const;
  // Sets every face's label. Throws InputError if the sizes or indices do not match.
  void set_labels(const Labels& labels);
  Labels labels() const;

  // Vertex indices of the faces that carry `label` (each vertex once, ascending).
  std::vector<int> label_vertices(int label) const;

  std::string origin;                 // the file it came from, for messages
  std::vector<std::string> warnings;  // what loading noticed and repaired

 private:
  TriMesh tri_;
  OpenMesh::FPropHandleT<int> label_prop_;
  std::vector<std::string> label_names_;
};

}  // namespace graft
