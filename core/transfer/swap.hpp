#pragma once
// The whole geometry transfer (Léon et al. 2016, Sec. 6): the selected region of an input mesh is
// replaced by a region of a target mesh, aligned (align.hpp) and fused (fuse.hpp) per connected
// component of the selection, into one labeled surface.
#include <Eigen/Core>
#include <algorithm>
#include <vector>

#include "core/transfer/align.hpp"
#include "core/transfer/fuse.hpp"

namespace graft::transfer {

// The user's correction of a new part around its rim, applied after the alignment: a twist about
// the rim's normal, a tilt about the rim's longest in-plane axis, a uniform scale, all about the
// rim's centre (the seam's soft ICP then closes what the change opened).
struct Adjustment {
  double twist_deg = 0.0;
  double tilt_deg = 0.0;
  double scale = 1.0;
  bool identity() const { return twist_deg == 0.0 && tilt_deg == 0.0 && scale == 1.0; }
};
// `t` followed by the adjustment around the rim `rim` (input coordinates); the rim's normal is
// signed towards `removed_centroid`, so a positive twist turns the same way on every hole.
Similarity adjust_around_rim(const Similarity& t, const std::vector<Vec3>& rim, const Vec3& removed_centroid,
                             const Adjustment& a);

struct SwapOptions {
  AlignOptions align;    // ring choice, Eq. 8 weights, ICP
  FuseOptions fuse;      // soft ICP, bridge, seam re-meshing
  Adjustment adjust;     // applied to every hole's new part
  int retries = 5;       // further tries with other settings while the fused surface intersects itself
  double overlap = 0.3;  // the target region grows ring by ring until its area is (1 + overlap) times the
                         // region's: the snapping band beyond the ellipsoid (Sec. 7's overlap size)
};

struct SwapReport {
  int components = 0;                 // holes, one per connected component of the selection
  int patches = 0;                    // usable components of the target region
  std::vector<int> patch_of_hole;     // which patch filled each hole
  std::vector<Alignment> alignments;  // per hole
  std::vector<SeamReport> seams;      // per hole
  double max_gap = 0.0;               // over every seam, after the soft ICP
  int rings = 0;                      // the largest ring index chosen by Eq. 5-6
  double align_ms = 0.0;              // cut, patches, pairing, ring choice and ICP (every try)
  double fuse_ms = 0.0;               // soft ICP, bridge, re-meshing and fairing (every try)
  int seam_rings = 0;                 // rings re-meshed on each side of the bridges
  int self_intersections = -1;        // after the last re-meshing (-1: not re-meshed)
  int donor_self_intersections = 0;   // of those, the ones the donor's parts had (Fused)
  // The intersecting pairs the swap made: the result is clean when this is 0 (the inputs' own
  // pairs, elsewhere, are theirs).
  int made_self_intersections() const {
    return self_intersections < 0 ? 0 : std::max(0, self_intersections - donor_self_intersections);
  }
  double seam_max_dihedral_deg = 0.0;  // seam smoothness: dihedral angles across the seam band's edges
  double seam_mean_dihedral_deg = 0.0;
  double mean_dihedral_deg = 0.0;  // the same mean over the rest of the surface, for comparison
  int attempts = 1;                // which try this result is (1: the options as given; see SwapOptions::retries)
  int tries = 1;                   // tries run before it was kept
};

struct SwapResult {
  Mesh mesh;
  SwapReport report;
};

// `input_descriptor` and `target_descriptor` are normalized descriptors in one label space (one
// row per vertex). Throws InputError for an empty selection or region, a selection covering the
// whole mesh or touching an open border, or a region without a usable disk.
SwapResult swap_region(const Mesh& input, const Eigen::MatrixXd& input_descriptor, const std::vector<int>& selection,
                       const Mesh& target, const Eigen::MatrixXd& target_descriptor, const std::vector<int>& region,
                       const SwapOptions& options = {});

// The alignment half of a swap: the region grown and cut into patches (split when it has fewer
// pieces than there are holes), one patch per hole, each aligned (and adjusted). `parts` point
// into `patches`.
struct AlignedParts {
  std::vector<Patch> patches;
  std::vector<Part> parts;
  std::vector<int> patch_of_hole;
};
AlignedParts align_parts(const Cut& cut, const Features& input, const Mesh& target, const Features& target_features,
                         const std::vector<int>& region, const SwapOptions& options);

// `region` plus whole rings around it until its vertex area reaches (1 + overlap) times its own
// (at most `max_rings` rings), sorted.
std::vector<int> grow_region(const Mesh& mesh, const std::vector<int>& region, double overlap, int max_rings = 12);

// What METHOD §5 asks of a transfer result.
struct SurfaceCheck {
  int components = 0;
  int boundary_loops = 0;
  bool manifold = false;       // every vertex a single fan
  int self_intersections = 0;  // intersecting face pairs (CGAL)
};
SurfaceCheck check_surface(const Mesh& mesh);

}  // namespace graft::transfer
