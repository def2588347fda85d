#include "core/mesh/mesh.hpp"

#include <algorithm>
#include <cctype>
#include <map>

#include <OpenMesh/Core/System/omstream.hh>

#include "core/util/error.hpp"

namespace graft {
namespace {

// OpenMesh prints its own line on stderr for every face it refuses ("PolyMeshT::add_face:
// complex vertex"); Graft reports the face itself as one InputError, so that line only doubles
// the message and breaks the one-line error contract. Its streams are switched off once.
void silence_openmesh() {
  static const bool silenced = [] {
    omerr().disable();
    omlog().disable();
    omout().disable();
    return true;
  }();
  (void)silenced;
}

}  // namespace

std::string label_key(const std::string& name) {
  std::string key = name;
  std::transform(key.begin(), key.end(), key.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return key;
}

int Labels::find(const std::string& name) const {
  const std::string key = label_key(name);
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (label_key(names[i]) == key) return static_cast<int>(i);
  }
  return kNone;
}

Mesh::Mesh() {
  silence_openmesh();
  tri_.add_property(label_prop_, "graft:label");
}

// OpenMesh copies properties with the kernel; the handle stays valid because the copy keeps
// the property order.
Mesh::Mesh(const Mesh& other) = default;
Mesh& Mesh::operator=(const Mesh& other) = default;

Mesh Mesh::from_surface(const Surface& surface, const std::string& origin) {
  Mesh mesh;
  mesh.origin = origin;
  TriMesh& tri = mesh.tri_;
  tri.reserve(surface.vertices.size(), surface.faces.size() * 3 / 2, surface.faces.size());
  std::vector<TriMesh::VertexHandle> handles;
  handles.reserve(surface.vertices.size());
  for (const Vec3& p : surface.vertices) handles.push_back(tri.add_vertex(TriMesh::Point(p.x(), p.y(), p.z())));
  const int n = surface.num_vertices();
  for (std::size_t f = 0; f < surface.faces.size(); ++f) {
    const Tri& t = surface.faces[f];
    for (int v : t) {
      if (v < 0 || v >= n) {
        throw InputError(origin + ": face " + std::to_string(f) + " refers to vertex " + std::to_string(v) +
                         ", but there are only " + std::to_string(n) + " vertices");
      }
    }
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
      throw InputError(origin + ": face " + std::to_string(f) + " repeats a vertex (" + std::to_string(t[0]) + " " +
                       std::to_string(t[1]) + " " + std::to_string(t[2]) + ")");
    }
    const auto fh = tri.add_face(handles[t[0]], handles[t[1]], handles[t[2]]);
    if (!fh.is_valid()) {
      throw InputError(origin + ": face " + std::to_string(f) + " (" + std::to_string(t[0]) + " " +
                       std::to_string(t[1]) + " " + std::to_string(t[2]) +
                       ") makes the mesh non-manifold (an edge shared by more than two faces, a "
                       "vertex joining separate fans, or an orientation flip)");
    }
  }
  for (auto fh : tri.faces()) tri.property(mesh.label_prop_, fh) = Labels::kNone;
  tri.update_normals();
  return mesh;
}

Surface Mesh::to_surface() const {
  Surface s;
  s.vertices.reserve(tri_.n_vertices());
  for (auto vh : tri_.vertices()) {
    const auto& p = tri_.point(vh);
    s.vertices.emplace_back(p[0], p[1], p[2]);
  }
  s.faces.reserve(tri_.n_faces());
  for (auto fh : tri_.faces()) {
    Tri t{};
    int i = 0;
    for (auto vh : tri_.fv_range(fh)) t[i++] = vh.idx();
    s.faces.push_back(t);
  }
  return s;
}

int Mesh::face_label(int face) const { return tri_.property(label_prop_, TriMesh::FaceHandle(face)); }

void Mesh::set_labels(const Labels& labels) {
  if (static_cast<int>(labels.face.size()) != num_faces()) {
    throw InputError(origin + ": labels cover " + std::to_string(labels.face.size()) + " faces but the mesh has " +
                     std::to_string(num_faces()));
  }
  const int count = static_cast<int>(labels.names.size());
  for (std::size_t f = 0; f < labels.face.size(); ++f) {
    const int l = labels.face[f];
    if (l != Labels::kNone && (l < 0 || l >= count)) {
      throw InputError(origin + ": face " + std::to_string(f) + " has label " + std::to_string(l) + " but only " +
                       std::to_string(count) + " names exist");
    }
  }
  label_names_ = labels.names;
  for (auto fh : tri_.faces()) tri_.property(label_prop_, fh) = labels.face[fh.idx()];
}

Labels Mesh::labels() const {
  Labels out;
  out.names = label_names_;
  if (label_names_.empty()) return out;
  out.face.reserve(tri_.n_faces());
  for (auto fh : tri_.faces()) out.face.push_back(tri_.property(label_prop_, fh));
  return out;
}

std::vector<int> Mesh::label_vertices(int label) const {
  std::vector<char> mark(tri_.n_vertices(), 0);
  for (auto fh : tri_.faces()) {
    if (tri_.property(label_prop_, fh) != label) continue;
    for (auto vh : tri_.fv_range(fh)) mark[vh.idx()] = 1;
  }
  std::vector<int> out;
  for (std::size_t v = 0; v < mark.size(); ++v) {
    if (mark[v]) out.push_back(static_cast<int>(v));
  }
  return out;
}

}  // namespace graft
