#pragma once
// A creature's posed skeleton and the implicit surface around it: every bone is a tapered
// capsule with an elliptical cross-section, and the surface is the zero set of a smooth
// (log-sum-exp) union of the capsules' approximate signed distances.
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/mesh/surface.hpp"

namespace graft::synth {

using Mat3 = Eigen::Matrix3d;

struct Bone {
  std::string name;       // unique within the family, e.g. "upperarm_l"
  std::string part;       // the face label, shared by left and right, e.g. "upperarm"
  int parent = -1;        // bone index, -1 for the root
  Vec3 a = Vec3::Zero();  // start (the end nearer the root)
  Vec3 b = Vec3::Zero();  // end
  // Columns: fx, fy (the cross-section axes) and the unit axis a -> b. Carried from the rest
  // pose by the pose rotations, so that angles around the bone mean the same on every creature.
  Mat3 frame = Mat3::Identity();
  double rx0 = 0.05, ry0 = 0.05;  // cross-section semi-axes at a (along fx, fy)
  double rx1 = 0.05, ry1 = 0.05;  // at b

  double length() const { return (b - a).norm(); }
};

// A bone-local description of a point: what the canonical coordinates are made of.
struct BoneLocal {
  double s = 0;         // (x - a) . axis / length, unclamped (< 0 or > 1 on the end caps)
  double t = 0;         // s clamped to [0, 1]
  double u = 0;         // lateral offset along fx divided by the semi-axis rx(t)
  double v = 0;         // lateral offset along fy divided by ry(t)
  double cap = 0;       // axial offset beyond the clamped end divided by the cap radius
  double distance = 0;  // approximate signed distance to the capsule surface
};

BoneLocal bone_local(const Bone& bone, const Vec3& x);

// Inverse of bone_local for the (t, u, v, cap) part: the point with these coordinates.
Vec3 bone_point(const Bone& bone, double t, double u, double v, double cap);

struct Skeleton {
  std::string family;  // "biped" or "quadruped"
  std::vector<Bone> bones;

  // Axis-aligned box holding every capsule, grown by `margin`.
  void bounds(Vec3& lo, Vec3& hi, double margin) const;
  // Uniform scale about the origin followed by a translation (radii scale too).
  void transform(double scale, const Vec3& offset);
  // Centers the skeleton's box at the origin and scales its largest side to `extent`.
  void normalize(double extent);
  // Clearance of every pair of bones (segment distance minus the two radii there), row-major
  // bones x bones; +infinity on the diagonal. Negative where two capsules overlap.
  std::vector<double> clearances() const;
};

// The smooth union of a skeleton's capsules. `blend` (mesh units) is the log-sum-exp
// temperature: how far the union rounds the creases where capsules meet.
class SkeletonField {
 public:
  SkeletonField(const Skeleton& skeleton, double blend);
  // Negative inside, positive outside, approximately a signed distance near the surface.
  double value(const Vec3& x) const;
  Vec3 gradient(const Vec3& x, double step) const;
  // The bone whose capsule is nearest (smallest signed distance) at x.
  int dominant_bone(const Vec3& x) const;

 private:
  const Skeleton& skeleton_;
  double blend_;
  std::vector<Vec3> lo_, hi_;  // per-bone boxes beyond which a bone's term is negligible
};

}  // namespace graft::synth
