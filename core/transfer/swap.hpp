#pragma once
// The whole geometry transfer (seed 002, Sec. 6): the selected region of an input mesh is
// replaced by a region of a target mesh, aligned (align.hpp) and fused (fuse.hpp) per connected
// component of the selection, into one labeled surface.
#include <Eigen/Core>
#include <vector>

#include "core/transfer/align.hpp"
#include "core/transfer/fuse.hpp"

namespace graft::transfer {

struct SwapOptions {
  AlignOptions align;    // ring choice, Eq. 8 weights, ICP
  FuseOptions fuse;      // soft ICP, bridge, seam re-meshing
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
  double align_ms = 0.0;              // cut, patches, pairing, ring choice and ICP
  double fuse_ms = 0.0;               // soft ICP, bridge, re-meshing and fairing
  int seam_rings = 0;                 // rings re-meshed on each side of the bridges
  int self_intersections = -1;        // after the last re-meshing (-1: not re-meshed)
  double seam_max_dihedral_deg = 0.0;   // seam smoothness: dihedral angles across the seam band's edges
  double seam_mean_dihedral_deg = 0.0;
  double mean_dihedral_deg = 0.0;       // the same mean over the rest of the surface, for comparison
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
