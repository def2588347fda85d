#pragma once
// Fusion of aligned patches into the holes (Léon et al. 2016, Sec. 6.2 after SnapPaste, Sharf et al.
// 2006; METHOD §4): a soft ICP over the overlap bands moves the two parts alternately onto each
// other by partial rigid transforms whose weight decays with the distance from the seam and
// whose support shrinks with the iterations; then the hole boundary and the patch boundary are
// bridged into one manifold surface and the seam band is re-meshed and faired with CGAL.
#include <vector>

#include "core/transfer/align.hpp"

namespace graft::transfer {

struct FuseOptions {
  double elasticity = 0.5;    // 0..1: support of the partial transforms shrinks by (1 - e) per iteration
  int iterations = 5;         // soft ICP iterations, the two parts moving alternately (author's code: 5)
  double band = 0.0;          // snapping band width in mesh units; 0: the measured overlap width
  int window = 0;             // seam vertices each local rigid transform is fitted over; 0: loop / 12
  MatchWeights weights;       // Eq. 8 for the snapping correspondences
  bool remesh = true;         // isotropic re-meshing + fairing of the seam band (CGAL)
  int remesh_iterations = 3;  // CGAL isotropic_remeshing iterations
  int seam_rings = 2;         // the re-meshed band: the bridge plus this many rings on each side; doubled
                              // (twice at most) while the result intersects itself
  bool repair = true;         // then, while it still does, CGAL's local self-intersection removal
                              // (a few crossings are repaired before the band is widened),
  int repair_most = 64;       // when the fusion made at most this many crossing pairs (more: a tangle)
  // Then what the repair leaves: the crossing faces and a few rings of faces around them re-meshed.
  bool remesh_crossings = true;
};

// One hole and the aligned patch that fills it.
struct Part {
  int hole = 0;
  const Patch* patch = nullptr;
  Alignment alignment;
};

struct SeamReport {
  int hole = 0;
  int ring = 0;             // the ring of Eq. 5-6 the patch was cut at
  double gap_before = 0.0;  // largest distance between the two boundary loops after alignment
  double max_gap = 0.0;     // the same after the soft ICP, just before bridging
  double band_width = 0.0;  // snapping band width used, mesh units
  int bridge_faces = 0;
  int loop_vertices = 0;  // hole boundary vertices
  // METHOD §5's direction error: the angle between rim centre -> removed part's centroid and rim
  // centre -> new part's centroid (after the soft ICP), degrees; the rim is the hole's border in
  // the input. A swap is in place at 40 degrees or less.
  double direction_deg = 0.0;
};

struct Fused {
  Mesh mesh;  // one surface: the input outside the holes, the patches inside
  std::vector<SeamReport> seams;
  int faired_vertices = 0;
  int seam_rings = 0;  // rings re-meshed on each side (widened when the seam folded)
  // Intersecting face pairs after the last re-meshing (and repair) with at least one face the
  // fusion made or moved (pairs of two untouched input faces are the input's own), other than
  // pairs of two faces that one new part carries rigidly (they cross where the donor's faces
  // do); -1: not re-meshed.
  int self_intersections = -1;
  // Of those, about how many the donor's parts bring with them: intersecting pairs within each
  // part as cut from the donor (rigid motion keeps them) that the count above includes; counted
  // only when self_intersections > 0.
  int donor_self_intersections = 0;
  int repaired = 0;  // pairs the local repair removed
  // Seam smoothness (METHOD §5): dihedral angles across the edges of the seam band (re-meshed
  // faces, or the bridge without re-meshing), and the mean over the rest of the surface.
  double seam_max_dihedral_deg = 0.0;
  double seam_mean_dihedral_deg = 0.0;
  double mean_dihedral_deg = 0.0;
  // Wall milliseconds per step, for the benchmark's breakdown: joining the parts (patch meshes,
  // soft ICP, bridges), re-meshing the band, counting intersections (every attempt summed), the
  // local repair, and building the result (mesh, labels, seam measures).
  struct Timings {
    double join_ms = 0, remesh_ms = 0, intersections_ms = 0, repair_ms = 0, finish_ms = 0;
    int attempts = 0;  // band widths tried
  } timings;
};

// `target` holds the features of the mesh the patches were cut from.
Fused fuse(const Cut& cut, const Features& input, const Features& target, const std::vector<Part>& parts,
           const FuseOptions& options = {});

// Triangle strip joining two boundary loops that face each other: `a` and `b` in their own
// boundary-halfedge order (so they run opposite ways), vertex indices into `positions`. Marches
// both loops choosing the shorter diagonal each step.
std::vector<Tri> bridge_loops(const std::vector<int>& a, const std::vector<int>& b, const std::vector<Vec3>& positions);

}  // namespace graft::transfer
