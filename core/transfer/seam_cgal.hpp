#pragma once
// The CGAL side of the transfer room (CGAL translation units compile slowly: this is the only
// one here): local re-meshing and fairing of the seam band, and the self-intersection check.
#include <utility>
#include <vector>

#include "core/mesh/surface.hpp"

namespace graft::transfer {

struct SeamRemeshOptions {
  double edge_length = 0.0;  // target edge length of isotropic_remeshing, mesh units
  int iterations = 3;        // isotropic_remeshing iterations
  bool fair = true;          // fair (tangent continuity) the vertices inside the band afterwards
};

// Re-meshes the faces marked in `band` (the rest is untouched apart from faces beside split
// border edges), fairs the band's inner vertices, and carries `face_label` to new faces (the
// label of the nearest old band face; beside split border edges, of the nearest old face next
// to the band). Only the band and the faces touching it are converted to CGAL. Face order
// changes (untouched faces first, in order); `band_out`, if given, marks the re-meshed band's
// faces of the result. Returns the number of faired vertices (0 when fairing is off or failed,
// in which case the re-meshed geometry stays). `origin_out`, if given, holds per face of the
// result the face of `surface` it is (untouched faces), or -1 for a face the re-meshing made.
int remesh_seam(Surface& surface, std::vector<int>& face_label, const std::vector<char>& band,
                const SeamRemeshOptions& options, std::vector<char>* band_out = nullptr,
                std::vector<int>* origin_out = nullptr);

// Local repair of self-intersections among the faces marked in `around` (CGAL's
// experimental::remove_self_intersections: the faces around each intersection are removed and
// the holes filled and smoothed, the genus kept; CGAL looks for intersections among those faces
// and the faces it makes, at every step, so `around` is best the crossing faces and a few rings
// about them). `face_label`, `band` and `changed` follow the faces (a new face takes the label
// of the nearest old changed face, is in the band and is changed; a face whose vertex the repair
// moved is changed).
// `tag` (empty, or one per face) follows the faces too: a new face, or an old one with a vertex
// the repair moved, gets -1. The caller counts what is left.
void repair_self_intersections(Surface& surface, std::vector<int>& face_label, std::vector<char>& band,
                               std::vector<char>& changed, std::vector<int>& tag, const std::vector<char>& around);

// Number of pairs of faces that intersect (CGAL::Polygon_mesh_processing::self_intersections).
int count_self_intersections(const Surface& surface);
// Those pairs themselves (faces of `surface`).
std::vector<std::pair<int, int>> self_intersecting_pairs(const Surface& surface);

// The intersecting face pairs with at least one face marked in `changed` (one char per face):
// each changed face is tested against every face whose bounding box meets its own (a box
// intersection of the changed faces against all faces), with CGAL's predicates and its rules
// for faces sharing an edge or a vertex, so the pairs found are exactly those of
// count_self_intersections that involve a changed face. A degenerate changed face counts once,
// as CGAL counts it. Pairs of two unchanged faces are not looked at: when the unchanged faces
// are the faces of an earlier surface with the same vertex positions and the same shared
// vertices, such a pair intersects now if and only if it did there.
// With `faces`: the faces of those pairs, each once, ascending.
int count_self_intersections(const Surface& surface, const std::vector<char>& changed,
                             std::vector<int>* faces = nullptr);
// The same with faces in groups: `group` holds per face -1 or a group id (>= 0) of changed
// faces, and pairs of two faces of one group are not looked at. Faces that one donor part carries
// rigidly form a group: they cross each other exactly where the donor's own faces do, so those
// pairs are the donor's, and leaving them out spares the bulk of the tests (a part's faces
// against their own neighbours). Empty `group`: no groups.
int count_self_intersections(const Surface& surface, const std::vector<char>& changed, const std::vector<int>& group,
                             std::vector<int>* faces = nullptr);

}  // namespace graft::transfer
