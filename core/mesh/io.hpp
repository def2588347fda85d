#pragma once
// Reading and writing meshes (OFF, OBJ, PLY, STL) and face labels (PSB `_labels.txt`,
// `.seg` + `.seg.names`, a PLY `label` property). Readers check everything they read and throw
// InputError naming the file, the line and the element; writers are atomic.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "core/mesh/mesh.hpp"

namespace graft {

namespace fs = std::filesystem;

// What a file holds before it becomes a Mesh: positions and polygons, and labels if the file
// carries them (PLY).
struct MeshFile {
  std::vector<Vec3> vertices;
  std::vector<std::vector<int>> polygons;  // 0-based; triangulated later
  std::vector<int> polygon_line;           // file line of each polygon (0 for binary files)
  std::optional<Labels> labels;            // from a PLY `label` property
};

// True for the extensions load_mesh understands (.off .obj .ply .stl, any case).
bool is_mesh_file(const fs::path& path);

// Parses the file; no topology checks yet. Throws InputError (unreadable, truncated, NaN/inf
// coordinates, face index out of range, unknown format).
MeshFile read_mesh_file(const fs::path& path);

struct LoadOptions {
  bool load_labels = true;         // look for labels next to the mesh (CLI.md order)
  std::optional<fs::path> labels;  // explicit label file, overrides the search
  bool require_labels = false;     // throw if no labels are found
};

// Reads a mesh and its labels, validates and repairs it: polygons are fan-triangulated,
// faces with a repeated vertex and isolated vertices are removed (with warnings; vertex indices
// then refer to the repaired mesh), holes and several components are reported as warnings.
Mesh load_mesh(const fs::path& path, const LoadOptions& options = {});

// Finds the label file next to a mesh: `<stem>_labels.txt`, then `<stem>.seg`. Empty if none.
std::optional<fs::path> find_label_file(const fs::path& mesh_path);

// Reads labels for a mesh with `num_faces` faces. Throws InputError if a face is missing,
// appears twice, or does not exist.
Labels read_labels(const fs::path& path, int num_faces);
Labels read_psb_labels(const fs::path& path, int num_faces);
Labels read_seg_labels(const fs::path& path, int num_faces);

// Writes by extension (.off .obj .ply .stl); PLY keeps labels as a face property. Atomic.
void save_mesh(const Mesh& mesh, const fs::path& path);
// PSB `_labels.txt` (label line, then 1-based face indices), atomic. Unlabeled faces are skipped.
void save_psb_labels(const Labels& labels, const fs::path& path);
// The mesh and, when it has labels, `<stem>_labels.txt` beside it, as one unit: both files are
// written before either is renamed into place, the labels first and the mesh last, so that an
// interrupted save never leaves a new mesh beside old labels.
void save_mesh_and_labels(const Mesh& mesh, const fs::path& path);
// `<stem>_labels.txt` beside a mesh path.
fs::path psb_labels_path(const fs::path& mesh_path);

// Selection files: one 0-based vertex index per line (blank lines, `#` comments and a UTF-8 byte
// order mark are ignored). Throws InputError naming the line, or for a file without an index.
std::vector<int> read_selection(const fs::path& path, int num_vertices);
void save_selection(const std::vector<int>& vertices, const fs::path& path);

}  // namespace graft
