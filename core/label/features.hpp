#pragma once
// Per-face shape descriptors for learned labeling (van Kaick et al. 2011, Sec. 4, after Kalogerakis
// et al. 2010): principal components and curvature of neighbourhoods at several scales, the shape
// diameter function, average geodesic distance, coarse geodesic shape contexts, and (from
// Kalogerakis et al., not in van Kaick et al.'s list) spin images. Every value is scale-invariant:
// lengths are divided by sqrt(surface area) or by a mesh statistic, so a mesh scaled by 3 gets the
// same features.
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "core/label/face_graph.hpp"
#include "core/mesh/surface.hpp"

namespace graft::label {

// faces x features, column-major (the classifier scans one feature over all faces at a time).
using FeatureMatrix = Eigen::MatrixXf;

struct FeatureOptions {
  // Neighbourhood radii for PCA and curvature, as fractions of sqrt(surface area).
  std::vector<double> scales{0.025, 0.05, 0.1, 0.2};
  int geodesic_sources = 64;     // farthest-point sources for average geodesic distance and contexts
  int sdf_rays = 24;             // rays per face for the shape diameter function
  double sdf_cone_degrees = 60;  // full opening angle of the ray cone (Shapira et al. use 120)
  // Distance to the mesh's reflective symmetry plane and the normal's angle to it (3 columns,
  // last). Off in models saved before it existed, so their feature columns stay as they were.
  bool symmetry = true;
  // Spin image of the neighbourhood at the largest scale (25 columns, after the symmetry ones):
  // the area of the faces around, binned by distance from the face's normal axis (5 bins) x
  // height along it (5 bins), as a fraction of the neighbourhood's area. Off in models saved
  // before it existed (docs/MODEL_FORMAT.md).
  bool spin = true;

  bool operator==(const FeatureOptions& o) const {
    return scales == o.scales && geodesic_sources == o.geodesic_sources && sdf_rays == o.sdf_rays &&
           sdf_cone_degrees == o.sdf_cone_degrees && symmetry == o.symmetry && spin == o.spin;
  }
};

// Where each face lies relative to the geodesic sources of face_features: the ring (distance
// bin of the geodesic shape context) of every source seen from every face, and the source whose
// cell holds the face. The contextual label features (context.hpp) pool a first labeling over
// these rings; kept so that they cost no second geodesic solve.
struct SourceGeometry {
  int sources = 0;
  std::vector<std::uint8_t> ring;  // faces x sources, row-major; kNoRing when unreachable
  std::vector<int> cell;           // per face: nearest source, -1 if none is reachable
  static constexpr std::uint8_t kNoRing = 255;
  static constexpr int kRings = 5;  // distance bins: < 0.1, 0.2, 0.4, 0.8, beyond (x sqrt(area))
};

// Column names, in order (e.g. "pca.l2/l1@0.05", "sdf/sqrtA", "gsc.d2.a1", "spin.r0.h4@0.2").
std::vector<std::string> feature_names(const FeatureOptions& options);

// Features of every face. Parallel over faces (oneTBB). Accepts boundaries, several components
// and degenerate faces (their values are finite, just uninformative).
FeatureMatrix face_features(const Surface& surface, const FaceGraph& graph, const FeatureOptions& options,
                            SourceGeometry* sources = nullptr);
FeatureMatrix face_features(const Surface& surface, const FeatureOptions& options = {});

// Shape diameter per face in mesh units (median length of the rays cast inward in a cone around
// the inverted normal that leave through the back of a face). Implemented with CGAL's AABB tree
// in its own translation unit. Faces whose rays all miss get the mesh's median.
std::vector<double> shape_diameter(const Surface& surface, const FaceGraph& graph, int rays, double cone_degrees);

// The plane n.x = offset in which the mesh is most nearly its own mirror image: candidates
// through the area centroid (the principal axes and 96 directions over a hemisphere), the best
// three refined by Nelder-Mead (NLopt), scored by mirrored surface samples' capped distance to
// the surface (CGAL's AABB tree). `cost` is 0 for a perfect mirror and 1 when nothing matches.
// Bilateral shapes (animals, planes, most man-made objects) put their paired parts (wings,
// fins, legs) off the plane and their single ones (tail, head, body) on it.
struct SymmetryPlane {
  Vec3 normal = Vec3(1, 0, 0);
  double offset = 0.0;
  double cost = 1.0;
};
SymmetryPlane reflective_symmetry(const Surface& surface, const FaceGraph& graph);

}  // namespace graft::label
