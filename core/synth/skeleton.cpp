#include "core/synth/skeleton.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace graft::synth {

namespace {

double lerp(double x0, double x1, double t) { return x0 + (x1 - x0) * t; }

// Closest points of segments [p0,p1] and [q0,q1]: parameters (s, t) in [0,1]. The textbook
// clamped solution of the 2x2 normal equations; no library offers it for plain Eigen vectors.
void closest_segment_params(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1, double& s, double& t) {
  const Vec3 d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  const double eps = 1e-14;
  if (a <= eps && e <= eps) {
    s = t = 0;
    return;
  }
  if (a <= eps) {
    s = 0;
    t = std::clamp(f / e, 0.0, 1.0);
    return;
  }
  const double c = d1.dot(r);
  if (e <= eps) {
    t = 0;
    s = std::clamp(-c / a, 0.0, 1.0);
    return;
  }
  const double b = d1.dot(d2), denom = a * e - b * b;
  s = denom > eps ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
  t = (b * s + f) / e;
  if (t < 0) {
    t = 0;
    s = std::clamp(-c / a, 0.0, 1.0);
  } else if (t > 1) {
    t = 1;
    s = std::clamp((b - c) / a, 0.0, 1.0);
  }
}

double max_radius(const Bone& bone, double t) {
  return std::max(lerp(bone.rx0, bone.rx1, t), lerp(bone.ry0, bone.ry1, t));
}

}  // namespace

BoneLocal bone_local(const Bone& bone, const Vec3& x) {
  BoneLocal out;
  const Vec3 axis = bone.frame.col(2);
  const double len = std::max(bone.length(), 1e-12);
  const Vec3 rel = x - bone.a;
  const double along = rel.dot(axis);
  out.s = along / len;
  out.t = std::clamp(out.s, 0.0, 1.0);
  const double rx = lerp(bone.rx0, bone.rx1, out.t);
  const double ry = lerp(bone.ry0, bone.ry1, out.t);
  const double rz = std::min(rx, ry);
  const double wx = rel.dot(bone.frame.col(0));
  const double wy = rel.dot(bone.frame.col(1));
  const double e = (out.s - out.t) * len;
  out.u = wx / rx;
  out.v = wy / ry;
  out.cap = e / rz;
  // Distance to the ellipsoidal cross-section measured along the ray from the axis: exact for
  // round capsules, a close approximation for the mildly elliptical ones used here.
  const double k = std::sqrt(out.u * out.u + out.v * out.v + out.cap * out.cap);
  const double r = std::sqrt(wx * wx + wy * wy + e * e);
  out.distance = k > 1e-12 ? (k - 1.0) * r / k : -rz;
  return out;
}

Vec3 bone_point(const Bone& bone, double t, double u, double v, double cap) {
  const double rx = lerp(bone.rx0, bone.rx1, t);
  const double ry = lerp(bone.ry0, bone.ry1, t);
  const double rz = std::min(rx, ry);
  return bone.a + bone.frame.col(2) * (t * bone.length() + cap * rz) + bone.frame.col(0) * (u * rx) +
         bone.frame.col(1) * (v * ry);
}

void Skeleton::bounds(Vec3& lo, Vec3& hi, double margin) const {
  lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  hi = -lo;
  for (const Bone& bone : bones) {
    const double r0 = std::max(bone.rx0, bone.ry0) + margin;
    const double r1 = std::max(bone.rx1, bone.ry1) + margin;
    lo = lo.cwiseMin(bone.a - Vec3::Constant(r0)).cwiseMin(bone.b - Vec3::Constant(r1));
    hi = hi.cwiseMax(bone.a + Vec3::Constant(r0)).cwiseMax(bone.b + Vec3::Constant(r1));
  }
}

void Skeleton::transform(double scale, const Vec3& offset) {
  for (Bone& bone : bones) {
    bone.a = bone.a * scale + offset;
    bone.b = bone.b * scale + offset;
    bone.rx0 *= scale;
    bone.ry0 *= scale;
    bone.rx1 *= scale;
    bone.ry1 *= scale;
  }
}

void Skeleton::normalize(double extent) {
  Vec3 lo, hi;
  bounds(lo, hi, 0.0);
  const double scale = extent / (hi - lo).maxCoeff();
  transform(scale, -0.5 * (lo + hi) * scale);
}

std::vector<double> Skeleton::clearances() const {
  const int n = static_cast<int>(bones.size());
  std::vector<double> out(static_cast<std::size_t>(n) * n, std::numeric_limits<double>::infinity());
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      double s = 0, t = 0;
      closest_segment_params(bones[i].a, bones[i].b, bones[j].a, bones[j].b, s, t);
      const Vec3 p = bones[i].a + s * (bones[i].b - bones[i].a);
      const Vec3 q = bones[j].a + t * (bones[j].b - bones[j].a);
      out[i * n + j] = out[j * n + i] = (p - q).norm() - max_radius(bones[i], s) - max_radius(bones[j], t);
    }
  }
  return out;
}

SkeletonField::SkeletonField(const Skeleton& skeleton, double blend) : skeleton_(skeleton), blend_(blend) {
  // Beyond 12 blend widths a capsule's term exp(-d / blend) is below 1e-5 of the nearest one's.
  const double margin = 12.0 * blend;
  for (const Bone& bone : skeleton.bones) {
    const double r0 = std::max(bone.rx0, bone.ry0) + margin;
    const double r1 = std::max(bone.rx1, bone.ry1) + margin;
    lo_.push_back(bone.a.cwiseMin(bone.b) - Vec3::Constant(std::max(r0, r1)));
    hi_.push_back(bone.a.cwiseMax(bone.b) + Vec3::Constant(std::max(r0, r1)));
  }
}

double SkeletonField::value(const Vec3& x) const {
  // Log-sum-exp smooth minimum, order-independent; shifted by the minimum for stability.
  double d[64];
  int count = 0;
  double dmin = std::numeric_limits<double>::infinity();
  const int n = static_cast<int>(skeleton_.bones.size());
  for (int i = 0; i < n && count < 64; ++i) {
    if ((x.array() < lo_[i].array()).any() || (x.array() > hi_[i].array()).any()) continue;
    d[count] = bone_local(skeleton_.bones[i], x).distance;
    dmin = std::min(dmin, d[count]);
    ++count;
  }
  if (count == 0) return 12.0 * blend_;
  double sum = 0;
  for (int i = 0; i < count; ++i) sum += std::exp(-(d[i] - dmin) / blend_);
  return std::min(dmin - blend_ * std::log(sum), 12.0 * blend_);
}

Vec3 SkeletonField::gradient(const Vec3& x, double step) const {
  Vec3 g;
  for (int k = 0; k < 3; ++k) {
    Vec3 dx = Vec3::Zero();
    dx[k] = step;
    g[k] = (value(x + dx) - value(x - dx)) / (2 * step);
  }
  return g;
}

int SkeletonField::dominant_bone(const Vec3& x) const {
  int best = 0;
  double best_d = std::numeric_limits<double>::infinity();
  for (int i = 0; i < static_cast<int>(skeleton_.bones.size()); ++i) {
    const double d = bone_local(skeleton_.bones[i], x).distance;
    if (d < best_d) {
      best_d = d;
      best = i;
    }
  }
  return best;
}

}  // namespace graft::synth
