#pragma once
// Semantic alignment of a target region onto the hole a selection leaves (Léon et al. 2016, Sec. 6.1;
// METHOD §3): cut the selection out (one hole per connected component), cut the target region
// into disk-like patches, pair patches with holes, choose the ring of each patch whose
// descriptors match the hole boundary (Eq. 5-6), and run a rigid ICP (Umeyama, optional scale)
// on the correspondences of Eq. 7-8.
#include <Eigen/Core>
#include <vector>

#include "core/mesh/mesh.hpp"

namespace graft::transfer {

// The four weights of Eq. 8. Each term is made unitless so that the weights compare:
// position in units of the hole boundary's mean radius, normal angle divided by pi, Gaussian
// curvature times the squared radius, descriptor distance in normalized descriptor units (over
// the dimensions finite on both vertices). Defaults are the author's code (METHOD §3); the
// paper prints 0.2 / 0. / 0.2 / 0.4.
struct MatchWeights {
  double position = 0.4;   // a1: ||v - x||
  double normal = 0.2;     // a2: angle(N_v, N_x)
  double curvature = 0.0;  // a3: |K_v - K_x|
  double semantic = 0.4;   // a4: ||d(v) - d(x)||
  // The purely geometric variant (semantic weight 0), for comparison.
  static MatchWeights geometric() { return {0.4, 0.2, 0.0, 0.0}; }
};

struct AlignOptions {
  MatchWeights weights;         // Eq. 8
  bool scale = true;            // ICP estimates a uniform scale too (Umeyama); the coarse scale always applies
  int max_iterations = 50;      // ICP stops earlier when the correspondences stop changing
  int ring = -1;                // force this ring; -1: Eq. 5-6 (ring 0 for the geometric variant)
  double max_ring_depth = 0.5;  // candidate rings go at most this fraction of the patch depth in
  // The rim ICP starts from the whole-region fit (region_fit.hpp) and is kept when it rotates the
  // part by at most `max_turn_deg` from it (the region fixes the direction and roll, the rim the
  // seam). false: the rim alone (the paper's Sec. 6.1), with the coarse and descriptor-only starts.
  bool whole_region = true;
  double max_turn_deg = 8.0;
  // Where the rim ICP is clamped, its ring's centre stays where the rim put it, and a part that
  // this shift turns more than `max_turn_deg` off the region's direction (seen from the rim's
  // centre) is turned back about that centre until it is `max_turn_deg` off. false: the clamped
  // fit as it is (the swap's second try when the first intersects itself).
  bool keep_region_direction = true;
  // The whole-region fit applies to parts whose removed centroid stands at least this far off the
  // rim's plane, in rim radii; shallower patches are aligned by the rim alone.
  double min_region_depth = 0.5;
  // Parts from this depth up to `min_region_depth` are aligned both ways, by the region and by the
  // rim alone, and keep the alignment whose part points closer to the removed part's direction.
  double min_compared_depth = 0.25;
};

// Per-vertex quantities Eq. 8 compares, for one whole mesh.
struct Features {
  std::vector<Vec3> position;
  std::vector<Vec3> normal;                     // area-weighted, unit
  std::vector<double> curvature;                // Gaussian curvature: angle defect over vertex area
  const Eigen::MatrixXd* descriptor = nullptr;  // vertices x label space, normalized; not owned
};
// `descriptor` must outlive the result and have one row per vertex.
Features compute_features(const Mesh& mesh, const Eigen::MatrixXd& descriptor);

// Descriptor distance over the dimensions finite on both rows (a label one mesh lacks says
// nothing, as in the ellipsoid's q).
double descriptor_distance(const Eigen::MatrixXd& a, int ra, const Eigen::MatrixXd& b, int rb);

// A similarity transform x -> scale * rotation * x + translation.
struct Similarity {
  double scale = 1.0;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Vec3 translation = Vec3::Zero();
  Vec3 apply(const Vec3& x) const { return scale * (rotation * x) + translation; }
};

// The input without the selection.
struct Hole {
  std::vector<int> loop;         // boundary loop, vertices of Cut::kept, in boundary-halfedge order
  std::vector<int> faces;        // the input faces removed for this hole
  double area = 0.0;             // their area
  Vec3 centroid = Vec3::Zero();  // their area-weighted centroid
};
struct Cut {
  const Mesh* input = nullptr;     // the mesh cut (not owned: it must outlive the Cut)
  std::vector<char> removed;       // per input face: removed by some hole
  std::vector<int> removed_faces;  // the same faces, ascending
  std::vector<int> removed_edges;  // input edges with both faces removed, ascending
  std::vector<int> source;         // kept vertex -> input vertex
  std::vector<Hole> holes;         // one per connected component of the selection
};
// Removes every face touching a selected vertex, grown so that each hole is a disk with one
// manifold boundary loop (faces at pinched vertices and ears go too; pieces the selection
// encloses go with it). Throws InputError for an empty selection, one that covers a whole
// connected component, or one that touches a mesh boundary (the hole would merge with it).
// Works on the selection's neighbourhood only: the kept part is not built (fuse builds the
// surface it needs from the input and the removed faces; kept_mesh builds it as a Mesh). Kept
// vertices are numbered as deleting the removed faces from a copy of the input and collecting
// the garbage (OpenMesh) would number them.
Cut cut_selection(const Mesh& input, const std::vector<int>& selection);
// The input minus every hole, labels kept, as its own mesh (vertices numbered as Cut::source).
Mesh kept_mesh(const Cut& cut);

// One connected component of the target region, as its own mesh.
struct Patch {
  const Mesh* target = nullptr;  // the mesh the faces belong to (not owned: it must outlive the Patch)
  std::vector<int> faces;        // the target faces of the component, ascending
  std::vector<Tri> tris;         // the same faces in patch vertex indices
  std::vector<int> source;       // patch vertex -> target vertex (numbered by first use in `faces`)
  std::vector<int> loop;         // its boundary loop (patch vertices), boundary-halfedge order
  std::vector<int> ring;         // per patch vertex: edges from the loop (ring 0 = the loop)
  double area = 0.0;
  Vec3 centroid = Vec3::Zero();
  int num_vertices() const { return static_cast<int>(source.size()); }
};
// The patch as its own mesh, target labels kept (vertices numbered as Patch::source, faces as
// Patch::faces). extract_patches does not build it (alignment needs only the arrays); fuse does.
Mesh patch_mesh(const Patch& patch);
// The faces with every vertex in `region`, shrunk to manifold disks; components with fewer
// than `min_faces` faces are dropped. Throws InputError if nothing usable remains, or a
// component has no boundary (the region covers a closed component) or several.
std::vector<Patch> extract_patches(const Mesh& target, const std::vector<int>& region, int min_faces = 10);

// For each hole, its own patch: the one-to-one assignment of least total cost, where a cost adds
// the distance between the mean descriptors of the removed part and the patch to that of their
// centroids after a global translate + scale (each term over its mean). Exact up to 8 holes and
// patches, greedy beyond. Throws InputError when there are fewer patches than holes (no patch
// ever fills two holes).
std::vector<int> pair_patches(const Cut& cut, const std::vector<Patch>& patches, const Features& input,
                              const Features& target);

struct Alignment {
  Similarity transform;           // patch (target) coordinates -> input coordinates
  int ring = 0;                   // the ring chosen by Eq. 5-6
  std::vector<double> ring_cost;  // Eq. 6 per candidate ring
  int iterations = 0;             // ICP iterations of the kept start
  double residual = 0.0;          // mean wd of the final correspondences
  double rms = 0.0;               // RMS distance of the final correspondences, mesh units
  // Offset of the aligned patch (inside the chosen ring, area centroid) from the hole loop's
  // plane, in loop radii, positive on the removed part's side.
  double side = 0.0;
  bool turned = false;       // the ICP starts were turned half round to reach that side
  bool from_region = false;  // started from the whole-region fit
  // Angle between the part's direction (rim centre to part centroid) after the rim ICP and after
  // the whole-region fit, degrees; -1 when the rim ICP ran alone.
  double turn_deg = -1.0;
  bool rim_refined = true;   // false: the rim ICP rotated too far from the region's fit: clamped to the bound
  bool turned_back = false;  // the clamped part turned back towards the region's direction (keep_region_direction)
};

// Aligns one patch onto one hole: ring choice, coarse translate + scale, rigid ICP.
Alignment align_patch(const Features& input, const Cut& cut, int hole, const Features& target, const Patch& patch,
                      const AlignOptions& options = {});

// Eq. 8 for an input vertex and a (transformed) target vertex, `radius` the position unit.
double match_cost(const MatchWeights& w, double radius, const Features& fa, int a, const Vec3& pa, const Vec3& na,
                  const Features& fb, int b, const Vec3& pb, const Vec3& nb);

}  // namespace graft::transfer
