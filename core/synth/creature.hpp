#pragma once
// Synthetic creatures: a family skeleton (biped with the PSB Human labels, quadruped with the
// PSB FourLeg labels) with sampled proportions and pose, meshed as a closed 2-manifold with a
// label per face and canonical coordinates per vertex.
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "core/mesh/surface.hpp"
#include "core/synth/canonical.hpp"
#include "core/synth/skeleton.hpp"

namespace graft::synth {

// splitmix64: a tiny generator whose sequence is the same on every platform and standard
// library (std::uniform_real_distribution is not).
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next();
  double uniform(double lo, double hi);  // in [lo, hi)

 private:
  std::uint64_t state_;
};

// Every family: "biped", "quadruped".
const std::vector<std::string>& families();
// The family's label names in a fixed order (biped: the 8 PSB Human labels, quadruped: the 6
// PSB FourLeg labels). Throws InputError for an unknown family.
const std::vector<std::string>& family_labels(const std::string& family);

// What makes one creature: named proportions (lengths and thicknesses in the family's base
// units, factors) and pose angles (radians). std::map keeps manifests in a stable order.
struct CreatureParams {
  std::string family;
  std::map<std::string, double> proportions;
  std::map<std::string, double> pose;
};

// Proportions and pose drawn from the family's ranges.
CreatureParams random_params(const std::string& family, Rng& rng);
// Mean proportions in the rest pose: the frame of the canonical `rest_*` coordinates.
CreatureParams template_params(const std::string& family);

// Bones of the posed creature, centered, with the largest bounding-box side scaled to 1.8
// (like the PSB meshes, inside [-1, 1]). Y is up, the creature faces +Z, its left is +X.
Skeleton build_skeleton(const CreatureParams& params);

struct MeshingOptions {
  int target_vertices = 2000;  // the vertex count aimed at (reached within about 10%)
  double blend = 0.012;        // smooth-union width at the joints, in output units
  int remesh_iterations = 5;   // isotropic remeshing passes
};

struct Creature {
  CreatureParams params;
  Skeleton skeleton;                     // posed and normalized
  Surface surface;                       // closed, 2-manifold, one component, outward faces
  std::vector<std::string> label_names;  // family_labels(family)
  std::vector<int> face_label;           // face -> index into label_names
  CanonicalCoords canonical;             // one row per vertex
};

// Meshes the creature. Throws InputError if the parameters give an invalid mesh (overlapping
// limbs, several components); random_params only draws parameters that pass.
Creature make_creature(const CreatureParams& params, const MeshingOptions& options = {});
// The same creature at several resolutions (options.target_vertices is ignored): one grid
// extraction, then the coarsest is remeshed from it and each finer one from the previous.
std::vector<Creature> make_creature_resolutions(const CreatureParams& params, const std::vector<int>& targets,
                                                const MeshingOptions& options = {});

// Smallest gap between two bones that keep clear of each other in the rest pose (the pair in
// `worst`). Negative when two limbs overlap.
double limb_clearance(const CreatureParams& params, std::pair<int, int>* worst = nullptr);

// Draws parameters until the skeleton's non-adjacent limbs keep clear of one another.
CreatureParams random_valid_params(const std::string& family, Rng& rng);

// Topology summary used by the checks: a closed 2-manifold has every edge in exactly two
// faces, once in each direction.
struct SurfaceCheck {
  int boundary_edges = 0;        // edges with one face
  int nonmanifold_edges = 0;     // edges with more than two faces, or two faces in one direction
  int nonmanifold_vertices = 0;  // vertices whose faces form more than one fan
  int components = 0;
  int euler = 0;             // V - E + F
  int degenerate_faces = 0;  // area below 1e-12 or an angle below 0.5 degree
  double min_angle_deg = 0;
  double mean_edge = 0;
  bool closed_manifold() const { return boundary_edges == 0 && nonmanifold_edges == 0 && nonmanifold_vertices == 0; }
};
SurfaceCheck check_surface(const Surface& surface);

}  // namespace graft::synth
