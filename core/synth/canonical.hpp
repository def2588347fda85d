#pragma once
// Canonical coordinates: per vertex, where it sits on its family's skeleton. They give the
// ground-truth correspondence between two creatures of one family (any proportions, pose or
// resolution) used by the sub-part retrieval evaluation (METHOD.md §5).
//
// `<stem>_canonical.csv`: a header row, then one row per vertex in vertex order:
//   bone       bone index in the family skeleton (the same bone on every creature of the family)
//   bone_name  e.g. upperarm_l, leg_hr (l/r = left/right, f/h = front/hind)
//   part       the bone's label (a face label of the mesh), e.g. upperarm
//   t          position along the bone in [0, 1], 0 at the end nearer the root (torso)
//   angle      angle around the bone in radians, (-pi, pi], in the bone's own cross-section
//              frame (carried from the rest pose by the pose, so the same on every creature)
//   radial     distance from the bone axis over the bone's radius there (about 1 on the tube)
//   cap        signed distance beyond the bone's end over the cap radius (0 along the tube,
//              < 0 beyond the start, > 0 beyond the end)
//   rest_x, rest_y, rest_z  the same point on the family template (mean proportions, rest
//              pose, normalized like the meshes): a pose- and proportion-free position
#include <filesystem>
#include <string>
#include <vector>

#include "core/mesh/surface.hpp"

namespace graft::synth {

struct CanonicalPoint {
  int bone = 0;
  double t = 0, angle = 0, radial = 0, cap = 0;
  Vec3 rest = Vec3::Zero();
};

struct CanonicalCoords {
  std::vector<std::string> bone_names;  // bone index -> name
  std::vector<std::string> bone_parts;  // bone index -> label name
  std::vector<CanonicalPoint> vertex;   // vertex index -> coordinates
};

// The CSV text described above (fixed-precision numbers, so identical input gives identical
// bytes).
std::string canonical_csv(const CanonicalCoords& coords);
// Reads it back. Throws InputError naming the file and line.
CanonicalCoords read_canonical_csv(const std::filesystem::path& path);

// For every vertex of `to`, the vertex of `from` on the same bone whose rest position is
// nearest (-1 if `from` has no vertex on that bone).
std::vector<int> nearest_canonical(const CanonicalCoords& from, const CanonicalCoords& to);

// The ground truth of sub-part retrieval: the vertices of `to` whose nearest canonical
// neighbor in `from` (same bone, nearest rest position) lies in `from_vertices`. Independent
// of the two resolutions. Sorted ascending. Throws InputError for an index out of range.
std::vector<int> map_vertex_set(const CanonicalCoords& from, const std::vector<int>& from_vertices,
                                const CanonicalCoords& to);

}  // namespace graft::synth
