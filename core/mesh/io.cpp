#include "core/mesh/io.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "core/mesh/io_detail.hpp"
#include "core/mesh/topology.hpp"
#include "core/util/atomic_file.hpp"
#include "core/util/error.hpp"
#include "core/util/read_file.hpp"
#include "core/util/text.hpp"

// The readers are ours, not OpenMesh's: OpenMesh's readers drop non-manifold faces and bad
// indices with a console message, while Graft must reject or repair them with an error that
// names the file, the line and the element.

namespace graft {
namespace {

std::string format_double(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

}  // namespace

bool is_mesh_file(const fs::path& path) {
  const std::string ext = io_detail::lower(path.extension().string());
  return ext == ".off" || ext == ".obj" || ext == ".ply" || ext == ".stl";
}

MeshFile read_mesh_file(const fs::path& path) {
  const std::string ext = io_detail::lower(path.extension().string());
  if (!is_mesh_file(path)) {
    throw InputError(path.string() + ": unknown mesh format '" + ext + "' (use .off, .obj, .ply or .stl)");
  }
  const std::string data = io_detail::read_all(path);
  if (data.empty()) throw InputError(path.string() + ": the file is empty");
  if (ext == ".off") return io_detail::read_off(path, data);
  if (ext == ".obj") return io_detail::read_obj(path, data);
  if (ext == ".ply") return io_detail::read_ply(path, data);
  return io_detail::read_stl(path, data);
}

Mesh load_mesh(const fs::path& path, const LoadOptions& options) {
  MeshFile file = read_mesh_file(path);
  const std::string origin = path.string();
  std::vector<std::string> warnings;

  std::optional<Labels> labels = file.labels;
  if (options.labels) {
    labels = read_labels(*options.labels, static_cast<int>(file.polygons.size()));
  } else if (options.load_labels && !labels) {
    if (auto found = find_label_file(path)) labels = read_labels(*found, static_cast<int>(file.polygons.size()));
  }
  if (options.require_labels && !labels) {
    throw InputError(origin + ": no labels (looked for " + psb_labels_path(path).filename().string() + ", " +
                     path.stem().string() + ".seg and a PLY label property)");
  }

  // Fan-triangulate polygons; drop faces that repeat a vertex (they have no area and no
  // orientation, and OpenMesh cannot hold them).
  Surface surface;
  surface.vertices = std::move(file.vertices);
  std::vector<int> face_label;
  int polygons = 0, dropped = 0;
  for (std::size_t f = 0; f < file.polygons.size(); ++f) {
    const auto& poly = file.polygons[f];
    if (poly.size() > 3) ++polygons;
    for (std::size_t k = 1; k + 1 < poly.size(); ++k) {
      const Tri t{poly[0], poly[k], poly[k + 1]};
      if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
        ++dropped;
        continue;
      }
      surface.faces.push_back(t);
      face_label.push_back(labels ? labels->face[f] : Labels::kNone);
    }
  }
  if (polygons) warnings.push_back(std::to_string(polygons) + " polygons with more than 3 sides were triangulated");
  if (dropped) warnings.push_back(std::to_string(dropped) + " faces that repeat a vertex were removed");
  if (surface.faces.empty()) throw InputError(origin + ": the mesh has no faces");

  // Remove isolated vertices: geodesic solvers (CGAL's among them) fail on them.
  std::vector<int> remap(surface.vertices.size(), -1);
  for (const Tri& t : surface.faces)
    for (int v : t) remap[v] = 0;
  int kept = 0;
  for (int& r : remap) r = r == 0 ? kept++ : -1;
  const int isolated = static_cast<int>(surface.vertices.size()) - kept;
  if (isolated > 0) {
    std::vector<Vec3> vertices;
    vertices.reserve(kept);
    for (std::size_t v = 0; v < remap.size(); ++v)
      if (remap[v] >= 0) vertices.push_back(surface.vertices[v]);
    surface.vertices = std::move(vertices);
    for (Tri& t : surface.faces)
      for (int& v : t) v = remap[v];
    warnings.push_back(std::to_string(isolated) +
                       " isolated vertices were removed (vertex indices refer to the repaired mesh)");
  }

  Mesh mesh = Mesh::from_surface(surface, origin);
  if (labels) {
    Labels l;
    l.names = labels->names;
    l.face = std::move(face_label);
    mesh.set_labels(l);
  }
  int degenerate = 0;
  for (auto fh : mesh.tri().faces())
    if (mesh.tri().calc_face_area(fh) <= 1e-14) ++degenerate;
  if (degenerate) warnings.push_back(std::to_string(degenerate) + " faces have zero area");
  const auto loops = boundary_loops(mesh);
  if (!loops.empty())
    warnings.push_back("the mesh has " + std::to_string(loops.size()) + " boundary loops (holes or open borders)");
  const int components = connected_components(mesh).count;
  if (components > 1) warnings.push_back("the mesh has " + std::to_string(components) + " connected components");
  for (const auto& w : warnings) spdlog::warn("{}: {}", origin, w);
  mesh.warnings = std::move(warnings);
  return mesh;
}

namespace {

// The atomic write of a mesh file; `s` must outlive it.
AtomicWrite mesh_write(const Mesh& mesh, const Surface& s, const fs::path& path) {
  const std::string ext = io_detail::lower(path.extension().string());
  if (ext == ".off" || ext == ".obj") {
    return {path, [&s, ext](std::ostream& out) {
              std::string buf;
              buf.reserve(s.vertices.size() * 40 + s.faces.size() * 24);
              if (ext == ".off") {
                buf += "OFF\n" + std::to_string(s.num_vertices()) + " " + std::to_string(s.num_faces()) + " 0\n";
              }
              const char* vp = ext == ".off" ? "" : "v ";
              for (const Vec3& p : s.vertices) {
                buf += vp + format_double(p.x()) + " " + format_double(p.y()) + " " + format_double(p.z()) + "\n";
              }
              const int base = ext == ".off" ? 0 : 1;
              const char* fp = ext == ".off" ? "3 " : "f ";
              for (const Tri& t : s.faces) {
                buf += fp + std::to_string(t[0] + base) + " " + std::to_string(t[1] + base) + " " +
                       std::to_string(t[2] + base) + "\n";
              }
              out << buf;
            }};
  } else if (ext == ".ply") {
    return {path, [&mesh, &s](std::ostream& out) {
              const bool labeled = mesh.has_labels();
              out << "ply\nformat ascii 1.0\ncomment written by graft\n";
              if (labeled) {
                out << "comment graft_label_names";
                for (const auto& n : mesh.label_names()) out << " " << n;
                out << "\n";
              }
              out << "element vertex " << s.num_vertices()
                  << "\nproperty double x\nproperty double y\nproperty double z\n";
              out << "element face " << s.num_faces() << "\nproperty list uchar int vertex_indices\n";
              if (labeled) out << "property int label\n";
              out << "end_header\n";
              for (const Vec3& p : s.vertices)
                out << format_double(p.x()) << " " << format_double(p.y()) << " " << format_double(p.z()) << "\n";
              for (int f = 0; f < s.num_faces(); ++f) {
                out << "3 " << s.faces[f][0] << " " << s.faces[f][1] << " " << s.faces[f][2];
                if (labeled) out << " " << std::max(0, mesh.face_label(f));
                out << "\n";
              }
            }};
  } else if (ext == ".stl") {
    return {path,
            [&s](std::ostream& out) {
              char header[80] = "binary STL written by graft";
              out.write(header, 80);
              const std::uint32_t n = static_cast<std::uint32_t>(s.num_faces());
              out.write(reinterpret_cast<const char*>(&n), 4);
              for (const Tri& t : s.faces) {
                const Vec3 nrm =
                    (s.vertices[t[1]] - s.vertices[t[0]]).cross(s.vertices[t[2]] - s.vertices[t[0]]).normalized();
                float rec[12];
                for (int k = 0; k < 3; ++k) rec[k] = static_cast<float>(nrm[k]);
                for (int c = 0; c < 3; ++c)
                  for (int k = 0; k < 3; ++k) rec[3 + 3 * c + k] = static_cast<float>(s.vertices[t[c]][k]);
                out.write(reinterpret_cast<const char*>(rec), sizeof rec);
                const std::uint16_t attr = 0;
                out.write(reinterpret_cast<const char*>(&attr), 2);
              }
            },
            /*binary=*/true};
  }
  throw InputError(path.string() + ": unknown mesh format '" + ext + "' (use .off, .obj, .ply or .stl)");
}

std::string psb_labels_text(const Labels& labels) {
  std::vector<std::vector<int>> faces(labels.names.size());
  for (std::size_t f = 0; f < labels.face.size(); ++f) {
    if (labels.face[f] >= 0) faces[labels.face[f]].push_back(static_cast<int>(f) + 1);
  }
  std::string text;
  for (std::size_t l = 0; l < labels.names.size(); ++l) {
    if (faces[l].empty()) continue;
    text += labels.names[l] + "\r\n";
    for (std::size_t k = 0; k < faces[l].size(); ++k) text += (k ? " " : "") + std::to_string(faces[l][k]);
    text += "\r\n";
  }
  return text;
}

}  // namespace

void save_mesh(const Mesh& mesh, const fs::path& path) {
  const Surface s = mesh.to_surface();
  write_files_atomically({mesh_write(mesh, s, path)});
}

void save_psb_labels(const Labels& labels, const fs::path& path) {
  write_text_atomically(path, psb_labels_text(labels));
}

void save_mesh_and_labels(const Mesh& mesh, const fs::path& path) {
  if (!mesh.has_labels()) return save_mesh(mesh, path);
  const Surface s = mesh.to_surface();
  const std::string text = psb_labels_text(mesh.labels());
  // Labels first, the mesh last: a reader finds the mesh only once its labels are in place.
  write_files_atomically(
      {{psb_labels_path(path), [&text](std::ostream& out) { out << text; }, false}, mesh_write(mesh, s, path)});
}

std::vector<int> read_selection(const fs::path& path, int num_vertices) {
  const std::string data = io_detail::read_all(path);
  // A UTF-8 byte order mark, as some editors write, is not an index.
  const std::size_t start = data.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;
  std::vector<int> out;
  int last_line = 0;
  for (const io_detail::Token& t : io_detail::tokenize(data, start)) {
    if (t.line == last_line) {
      throw InputError(path.string() + ":" + std::to_string(t.line) +
                       ": more than one value on the line (a selection file has one vertex index per line)");
    }
    last_line = t.line;
    const long v = io_detail::parse_long(path, t, "vertex index");
    if (v < 0 || v >= num_vertices) {
      throw InputError(path.string() + ":" + std::to_string(t.line) + ": vertex index " + std::to_string(v) +
                       " is out of range (the mesh has vertices 0.." + std::to_string(num_vertices - 1) + ")");
    }
    out.push_back(static_cast<int>(v));
  }
  if (out.empty()) throw InputError(path.string() + ": the selection is empty (no vertex index in the file)");
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

void save_selection(const std::vector<int>& vertices, const fs::path& path) {
  std::string text;
  for (int v : vertices) text += std::to_string(v) + "\n";
  write_text_atomically(path, text);
}

}  // namespace graft
