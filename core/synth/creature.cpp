#include "core/synth/creature.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <unordered_map>

#include "core/mesh/adjacency.hpp"
#include "core/synth/marching_tetrahedra.hpp"
#include "core/synth/remesh.hpp"
#include "core/util/error.hpp"

namespace graft::synth {

std::uint64_t Rng::next() {
  std::uint64_t z = (state_ += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

double Rng::uniform(double lo, double hi) { return lo + (hi - lo) * static_cast<double>(next() >> 11) * 0x1.0p-53; }

namespace {

constexpr double kExtent = 1.8;      // largest bounding-box side of every creature
constexpr double kClearance = 0.04;  // minimum gap between non-adjacent limbs (output units)

const Vec3 kX(1, 0, 0), kY(0, 1, 0), kZ(0, 0, 1);

Mat3 rot(const Vec3& axis, double angle) { return Eigen::AngleAxisd(angle, axis).toRotationMatrix(); }
Mat3 columns(const Vec3& a, const Vec3& b, const Vec3& c) {
  Mat3 m;
  m << a, b, c;
  return m;
}
// Rest frames (fx, fy, axis), all right-handed.
const Mat3 kDown = columns(kX, kZ, -kY);
const Mat3 kUp = columns(kX, -kZ, kY);
const Mat3 kForward = Mat3::Identity();
const Mat3 kBack = columns(kX, -kY, -kZ);
const Mat3 kLeft = columns(kZ, -kY, kX);
const Mat3 kRight = columns(kZ, kY, -kX);

struct Range {
  const char* name;
  double lo, hi, rest;  // sampled in [lo, hi); `rest` is the template's value
};

const std::vector<Range> kBipedProportions = {
    {"torso_len", 0.48, 0.58, 0.53},    {"torso_width", 0.85, 1.2, 1.0},     {"shoulder_half", 0.15, 0.2, 0.175},
    {"hip_half", 0.085, 0.105, 0.095},  {"neck_len", 0.05, 0.09, 0.07},      {"head_radius", 0.085, 0.115, 0.1},
    {"upperarm_len", 0.26, 0.32, 0.29}, {"lowerarm_len", 0.23, 0.28, 0.255}, {"hand_len", 0.08, 0.11, 0.095},
    {"upperleg_len", 0.40, 0.48, 0.44}, {"lowerleg_len", 0.38, 0.46, 0.42},  {"foot_len", 0.17, 0.22, 0.195},
    {"limb_thickness", 0.8, 1.25, 1.0}};
const std::vector<Range> kBipedPose = {
    {"arm_raise_l", 0.35, 1.9, 0.8},  {"arm_raise_r", 0.35, 1.9, 0.8},  {"arm_swing_l", -0.35, 0.6, 0.0},
    {"arm_swing_r", -0.35, 0.6, 0.0}, {"elbow_l", 0.0, 1.2, 0.0},       {"elbow_r", 0.0, 1.2, 0.0},
    {"hip_swing_l", -0.35, 0.6, 0.0}, {"hip_swing_r", -0.35, 0.6, 0.0}, {"hip_spread", 0.04, 0.2, 0.1},
    {"knee_l", 0.0, 1.1, 0.0},        {"knee_r", 0.0, 1.1, 0.0},        {"neck_pitch", -0.3, 0.3, 0.0},
    {"head_yaw", -0.5, 0.5, 0.0},     {"spine_lean", -0.15, 0.2, 0.0}};
const std::vector<Range> kQuadrupedProportions = {
    {"body_len", 0.7, 1.0, 0.85},        {"body_thickness", 0.85, 1.2, 1.0}, {"neck_len", 0.2, 0.38, 0.29},
    {"head_len", 0.16, 0.26, 0.21},      {"head_size", 0.85, 1.2, 1.0},      {"earhorn_len", 0.07, 0.16, 0.11},
    {"leg_upper_len", 0.22, 0.32, 0.27}, {"leg_lower_len", 0.2, 0.3, 0.25},  {"paw_len", 0.06, 0.09, 0.075},
    {"leg_thickness", 0.8, 1.2, 1.0},    {"tail_len", 0.2, 0.45, 0.32},      {"tail_thickness", 0.8, 1.2, 1.0}};
const std::vector<Range> kQuadrupedPose = {
    {"neck_angle", 0.15, 1.0, 0.5},    {"head_pitch", -0.2, 0.6, 0.2},   {"head_yaw", -0.4, 0.4, 0.0},
    {"tail_angle", -0.9, 0.9, 0.0},    {"tail_curl", -0.6, 0.6, 0.0},    {"front_swing_l", -0.3, 0.3, 0.0},
    {"front_swing_r", -0.3, 0.3, 0.0}, {"hind_swing_l", -0.3, 0.3, 0.0}, {"hind_swing_r", -0.3, 0.3, 0.0},
    {"front_knee_l", 0.0, 0.7, 0.0},   {"front_knee_r", 0.0, 0.7, 0.0},  {"hind_knee_l", 0.0, 0.7, 0.0},
    {"hind_knee_r", 0.0, 0.7, 0.0},    {"leg_spread", 0.02, 0.12, 0.06}, {"earhorn_spread", 0.2, 0.7, 0.45}};

void check_family(const std::string& family) {
  if (family != "biped" && family != "quadruped")
    throw InputError("unknown creature family '" + family + "' (expected biped or quadruped)");
}

const std::vector<Range>& proportion_ranges(const std::string& family) {
  check_family(family);
  return family == "biped" ? kBipedProportions : kQuadrupedProportions;
}
const std::vector<Range>& pose_ranges(const std::string& family) {
  check_family(family);
  return family == "biped" ? kBipedPose : kQuadrupedPose;
}

class Builder {
 public:
  explicit Builder(const std::string& family) { skeleton.family = family; }
  int add(const std::string& name, const std::string& part, int parent, const Vec3& start, const Mat3& frame,
          double length, double rx0, double ry0, double rx1, double ry1) {
    Bone bone;
    bone.name = name;
    bone.part = part;
    bone.parent = parent;
    bone.a = start;
    bone.frame = frame;
    bone.b = start + frame.col(2) * length;
    bone.rx0 = rx0;
    bone.ry0 = ry0;
    bone.rx1 = rx1;
    bone.ry1 = ry1;
    skeleton.bones.push_back(bone);
    return static_cast<int>(skeleton.bones.size()) - 1;
  }
  const Bone& operator[](int i) const { return skeleton.bones[i]; }
  Skeleton skeleton;
};

Skeleton build_biped(const CreatureParams& p) {
  const auto P = [&](const char* name) { return p.proportions.at(name); };
  const auto Q = [&](const char* name) { return p.pose.at(name); };
  const double tw = P("torso_width"), lt = P("limb_thickness"), hr = P("head_radius");
  Builder b("biped");
  const Mat3 lean = rot(kX, Q("spine_lean"));
  const int pelvis = b.add("pelvis", "torso", -1, Vec3::Zero(), lean * kUp, 0.42 * P("torso_len"), 0.14 * tw, 0.10 * tw,
                           0.12 * tw, 0.085 * tw);
  const int chest = b.add("chest", "torso", pelvis, b[pelvis].b, lean * kUp, 0.58 * P("torso_len"), 0.12 * tw,
                          0.085 * tw, 0.155 * tw, 0.10 * tw);
  const Mat3 neck_rot = lean * rot(kX, Q("neck_pitch"));
  const Vec3 chest_axis = b[chest].frame.col(2);
  const int neck = b.add("neck", "torso", chest, b[chest].b - 0.02 * chest_axis, neck_rot * kUp, P("neck_len") + 0.02,
                         0.045 * std::sqrt(tw), 0.045 * std::sqrt(tw), 0.042 * std::sqrt(tw), 0.042 * std::sqrt(tw));
  const Mat3 head_rot = neck_rot * rot(kY, Q("head_yaw"));
  b.add("head", "head", neck, b[neck].b + b[neck].frame.col(2) * (0.55 * hr), head_rot * kUp, 0.55 * hr, 0.82 * hr,
        0.95 * hr, 0.78 * hr, 0.9 * hr);
  const Vec3 shoulder_base = b[chest].b - 0.05 * chest_axis;
  for (int side = 0; side < 2; ++side) {
    const double s = side == 0 ? 1.0 : -1.0;  // left is +X
    const std::string lr = side == 0 ? "_l" : "_r";
    const int clav = b.add("clavicle" + lr, "torso", chest, shoulder_base, lean * (side == 0 ? kLeft : kRight),
                           P("shoulder_half"), 0.055 * tw, 0.055 * tw, 0.05 * lt, 0.05 * lt);
    const Mat3 upper = lean * rot(kZ, s * Q(("arm_raise" + lr).c_str())) * rot(kX, -Q(("arm_swing" + lr).c_str()));
    const int ua = b.add("upperarm" + lr, "upperarm", clav, b[clav].b, upper * kDown, P("upperarm_len"), 0.048 * lt,
                         0.048 * lt, 0.037 * lt, 0.037 * lt);
    const Mat3 lower = upper * rot(kX, -Q(("elbow" + lr).c_str()));
    const int la = b.add("lowerarm" + lr, "lowerarm", ua, b[ua].b, lower * kDown, P("lowerarm_len"), 0.037 * lt,
                         0.037 * lt, 0.028 * lt, 0.03 * lt);
    b.add("hand" + lr, "hand", la, b[la].b, lower * kDown, P("hand_len"), 0.026 * lt, 0.045 * lt, 0.024 * lt,
          0.04 * lt);
  }
  for (int side = 0; side < 2; ++side) {
    const double s = side == 0 ? 1.0 : -1.0;
    const std::string lr = side == 0 ? "_l" : "_r";
    const int hip = b.add("hip" + lr, "torso", pelvis, Vec3(0, 0.03, 0), side == 0 ? kLeft : kRight,
                          P("hip_half") * (0.5 + 0.5 * lt) + 0.01, 0.095 * tw, 0.095 * tw, 0.075 * lt, 0.075 * lt);
    const Mat3 upper = rot(kZ, s * Q("hip_spread")) * rot(kX, -Q(("hip_swing" + lr).c_str()));
    const int ul = b.add("upperleg" + lr, "upperleg", hip, b[hip].b, upper * kDown, P("upperleg_len"), 0.075 * lt,
                         0.075 * lt, 0.05 * lt, 0.05 * lt);
    const Mat3 lower = upper * rot(kX, Q(("knee" + lr).c_str()));
    const int ll = b.add("lowerleg" + lr, "lowerleg", ul, b[ul].b, lower * kDown, P("lowerleg_len"), 0.05 * lt,
                         0.05 * lt, 0.036 * lt, 0.036 * lt);
    b.add("foot" + lr, "foot", ll, b[ll].b + Vec3(0, -0.02, -0.04), rot(kY, s * 0.15) * kForward, P("foot_len"),
          0.038 * lt, 0.03 * lt, 0.042 * lt, 0.022 * lt);
  }
  return b.skeleton;
}

Skeleton build_quadruped(const CreatureParams& p) {
  const auto P = [&](const char* name) { return p.proportions.at(name); };
  const auto Q = [&](const char* name) { return p.pose.at(name); };
  const double tw = P("body_thickness"), hs = P("head_size"), lt = P("leg_thickness"), tt = P("tail_thickness");
  const double len = P("body_len");
  Builder b("quadruped");
  const int rear = b.add("torso_rear", "torso", -1, Vec3(0, 0, -0.5 * len), kForward, 0.5 * len, 0.12 * tw, 0.14 * tw,
                         0.13 * tw, 0.155 * tw);
  const int front =
      b.add("torso_front", "torso", rear, b[rear].b, kForward, 0.5 * len, 0.13 * tw, 0.155 * tw, 0.125 * tw, 0.15 * tw);
  const int neck = b.add("neck", "neck", front, b[front].b + Vec3(0, 0.06 * tw, -0.04), rot(kX, -Q("neck_angle")),
                         P("neck_len"), 0.07 * hs, 0.08 * hs, 0.055 * hs, 0.06 * hs);
  const Mat3 head_rot = rot(kY, Q("head_yaw")) * rot(kX, Q("head_pitch"));
  const int head = b.add("head", "head", neck, b[neck].b, head_rot * kForward, P("head_len"), 0.07 * hs, 0.08 * hs,
                         0.04 * hs, 0.045 * hs);
  for (int side = 0; side < 2; ++side) {
    const double s = side == 0 ? 1.0 : -1.0;
    const std::string lr = side == 0 ? "_l" : "_r";
    const Vec3 base = b[head].a + head_rot * Vec3(s * 0.035 * hs, 0.05 * hs, -0.01);
    const Mat3 frame = head_rot * rot(kZ, -s * Q("earhorn_spread")) * rot(kX, -0.3) * kUp;
    b.add("earhorn" + lr, "earhorn", head, base, frame, P("earhorn_len"), 0.03 * hs, 0.03 * hs, 0.019 * hs, 0.019 * hs);
  }
  for (int end = 0; end < 2; ++end) {
    const bool is_front = end == 0;
    const std::string fh = is_front ? "f" : "h";
    for (int side = 0; side < 2; ++side) {
      const double s = side == 0 ? 1.0 : -1.0;
      const std::string lr = side == 0 ? "_l" : "_r";
      const std::string end_name = is_front ? "front" : "hind";
      const std::string suffix = "_" + fh + (side == 0 ? "l" : "r");
      const double z = is_front ? b[front].b.z() - 0.1 * len : b[rear].a.z() + 0.1 * len;
      const Vec3 joint(s * (0.09 * tw + 0.01), -0.06 * tw, z);
      // Hind legs zigzag (stifle forward, hock back) even at rest.
      const double swing = Q((end_name + "_swing" + lr).c_str()) + (is_front ? 0.0 : 0.25);
      const double knee = Q((end_name + "_knee" + lr).c_str()) + (is_front ? 0.0 : 0.45);
      const Mat3 upper = rot(kZ, s * Q("leg_spread")) * rot(kX, -swing);
      const int ul = b.add("leg_upper" + suffix, "leg", is_front ? front : rear, joint, upper * kDown,
                           P("leg_upper_len"), 0.065 * lt, 0.065 * lt, 0.045 * lt, 0.045 * lt);
      const Mat3 lower = upper * rot(kX, knee);
      const int ll = b.add("leg_lower" + suffix, "leg", ul, b[ul].b, lower * kDown, P("leg_lower_len"), 0.045 * lt,
                           0.045 * lt, 0.035 * lt, 0.035 * lt);
      b.add("paw" + suffix, "leg", ll, b[ll].b, kForward, P("paw_len"), 0.04 * lt, 0.028 * lt, 0.038 * lt, 0.022 * lt);
    }
  }
  const Mat3 tail_rot = rot(kX, Q("tail_angle"));
  const int t1 = b.add("tail_base", "tail", rear, b[rear].a + Vec3(0, 0.06 * tw, 0.03), tail_rot * kBack,
                       0.55 * P("tail_len"), 0.04 * tt, 0.04 * tt, 0.03 * tt, 0.03 * tt);
  b.add("tail_tip", "tail", t1, b[t1].b, tail_rot * rot(kX, Q("tail_curl")) * kBack, 0.45 * P("tail_len"), 0.03 * tt,
        0.03 * tt, 0.021 * tt, 0.021 * tt);
  return b.skeleton;
}

CreatureParams params_from(const std::string& family, Rng* rng) {
  CreatureParams p;
  p.family = family;
  for (const Range& r : proportion_ranges(family)) p.proportions[r.name] = rng ? rng->uniform(r.lo, r.hi) : r.rest;
  for (const Range& r : pose_ranges(family)) p.pose[r.name] = rng ? rng->uniform(r.lo, r.hi) : r.rest;
  return p;
}

// ---------------------------------------------------------------- labels
struct EdgeKey {
  static std::uint64_t of(int a, int b) {
    return static_cast<std::uint64_t>(std::min(a, b)) << 32 | static_cast<std::uint32_t>(std::max(a, b));
  }
};

// Face -> its three edge-adjacent faces (-1 where missing).
std::vector<std::array<int, 3>> face_neighbors(const Surface& s) {
  std::unordered_map<std::uint64_t, std::vector<int>> edge_faces;
  edge_faces.reserve(s.faces.size() * 2);
  for (int f = 0; f < s.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) edge_faces[EdgeKey::of(s.faces[f][k], s.faces[f][(k + 1) % 3])].push_back(f);
  std::vector<std::array<int, 3>> out(s.faces.size(), {-1, -1, -1});
  for (int f = 0; f < s.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      for (int g : edge_faces[EdgeKey::of(s.faces[f][k], s.faces[f][(k + 1) % 3])])
        if (g != f) out[f][k] = g;
    }
  }
  return out;
}

// Makes every bone's faces one edge-connected patch: smaller patches of a bone join the bone
// that surrounds them most (the dominant-capsule rule can leave specks where capsules cross).
void merge_islands(std::vector<int>& face_bone, const std::vector<std::array<int, 3>>& nbr, int bones) {
  const int n = static_cast<int>(face_bone.size());
  for (int pass = 0; pass < 8; ++pass) {
    std::vector<int> comp(n, -1);
    std::vector<int> comp_size, comp_bone;
    for (int f = 0; f < n; ++f) {
      if (comp[f] >= 0) continue;
      const int id = static_cast<int>(comp_size.size());
      comp_size.push_back(0);
      comp_bone.push_back(face_bone[f]);
      std::vector<int> stack{f};
      comp[f] = id;
      while (!stack.empty()) {
        const int g = stack.back();
        stack.pop_back();
        ++comp_size[id];
        for (int h : nbr[g])
          if (h >= 0 && comp[h] < 0 && face_bone[h] == face_bone[f]) {
            comp[h] = id;
            stack.push_back(h);
          }
      }
    }
    std::vector<int> largest(bones, -1);
    for (int c = 0; c < static_cast<int>(comp_size.size()); ++c) {
      int& best = largest[comp_bone[c]];
      if (best < 0 || comp_size[c] > comp_size[best]) best = c;
    }
    bool changed = false;
    for (int c = 0; c < static_cast<int>(comp_size.size()); ++c) {
      if (largest[comp_bone[c]] == c) continue;
      std::vector<int> votes(bones, 0);
      for (int f = 0; f < n; ++f) {
        if (comp[f] != c) continue;
        for (int h : nbr[f])
          if (h >= 0 && comp[h] != c) ++votes[face_bone[h]];
      }
      const int to = static_cast<int>(std::max_element(votes.begin(), votes.end()) - votes.begin());
      for (int f = 0; f < n; ++f)
        if (comp[f] == c) face_bone[f] = to;
      changed = true;
    }
    if (!changed) return;
  }
}

}  // namespace

const std::vector<std::string>& families() {
  static const std::vector<std::string> all{"biped", "quadruped"};
  return all;
}

const std::vector<std::string>& family_labels(const std::string& family) {
  static const std::vector<std::string> biped{"head", "torso",    "upperarm", "lowerarm",
                                              "hand", "upperleg", "lowerleg", "foot"};
  static const std::vector<std::string> quadruped{"head", "neck", "torso", "leg", "tail", "earhorn"};
  check_family(family);
  return family == "biped" ? biped : quadruped;
}

CreatureParams random_params(const std::string& family, Rng& rng) { return params_from(family, &rng); }
CreatureParams template_params(const std::string& family) { return params_from(family, nullptr); }

Skeleton build_skeleton(const CreatureParams& params) {
  check_family(params.family);
  for (const auto* ranges : {&proportion_ranges(params.family), &pose_ranges(params.family)})
    for (const Range& r : *ranges)
      if (!params.proportions.count(r.name) && !params.pose.count(r.name))
        throw InputError(params.family + " parameters lack '" + r.name + "'");
  Skeleton skeleton = params.family == "biped" ? build_biped(params) : build_quadruped(params);
  skeleton.normalize(kExtent);
  return skeleton;
}

double limb_clearance(const CreatureParams& params, std::pair<int, int>* worst) {
  // Pairs that touch in the rest pose are joints or designed contacts (both hips on the
  // pelvis); every other pair must keep clear.
  const std::vector<double> rest = build_skeleton(template_params(params.family)).clearances();
  const Skeleton skeleton = build_skeleton(params);
  const std::vector<double> now = skeleton.clearances();
  const int n = static_cast<int>(skeleton.bones.size());
  double worst_gap = std::numeric_limits<double>::infinity();
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j)
      if (rest[i * n + j] >= kClearance && now[i * n + j] < worst_gap) {
        worst_gap = now[i * n + j];
        if (worst) *worst = {i, j};
      }
  return worst_gap;
}

CreatureParams random_valid_params(const std::string& family, Rng& rng) {
  for (int attempt = 0; attempt < 200; ++attempt) {
    CreatureParams p = random_params(family, rng);
    if (limb_clearance(p) >= kClearance) return p;
  }
  throw InputError("could not draw a " + family + " whose limbs keep clear of each other");
}

SurfaceCheck check_surface(const Surface& s) {
  SurfaceCheck out;
  const int nv = s.num_vertices();
  std::unordered_map<std::uint64_t, int> directed;  // (a -> b) -> count
  std::unordered_map<std::uint64_t, int> undirected;
  directed.reserve(s.faces.size() * 3);
  double min_angle = 180, edge_sum = 0;
  for (const Tri& t : s.faces) {
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      ++directed[static_cast<std::uint64_t>(a) << 32 | static_cast<std::uint32_t>(b)];
      ++undirected[EdgeKey::of(a, b)];
    }
    const Vec3 &p = s.vertices[t[0]], &q = s.vertices[t[1]], &r = s.vertices[t[2]];
    const double area = 0.5 * (q - p).cross(r - p).norm();
    double tri_min = 180;
    for (int k = 0; k < 3; ++k) {
      const Vec3& o = s.vertices[t[k]];
      const Vec3 e1 = s.vertices[t[(k + 1) % 3]] - o, e2 = s.vertices[t[(k + 2) % 3]] - o;
      const double c = e1.dot(e2) / std::max(e1.norm() * e2.norm(), 1e-300);
      tri_min = std::min(tri_min, std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / M_PI);
      edge_sum += e1.norm();
    }
    min_angle = std::min(min_angle, tri_min);
    if (area < 1e-12 || tri_min < 0.5) ++out.degenerate_faces;
  }
  for (const auto& [key, count] : undirected) {
    if (count == 1) ++out.boundary_edges;
    if (count > 2) ++out.nonmanifold_edges;
  }
  for (const auto& [key, count] : directed)
    if (count > 1) ++out.nonmanifold_edges;
  // Vertex links: the opposite edges of a manifold vertex's faces form one cycle.
  std::vector<std::vector<std::pair<int, int>>> link(nv);
  for (const Tri& t : s.faces)
    for (int k = 0; k < 3; ++k) link[t[k]].push_back({t[(k + 1) % 3], t[(k + 2) % 3]});
  for (int v = 0; v < nv; ++v) {
    if (link[v].empty()) continue;
    std::unordered_map<int, int> next;
    for (auto [a, b] : link[v]) next[a] = b;
    int steps = 0, at = link[v][0].first;
    do {
      auto it = next.find(at);
      if (it == next.end()) break;
      at = it->second;
      ++steps;
    } while (at != link[v][0].first && steps <= static_cast<int>(link[v].size()));
    if (steps != static_cast<int>(link[v].size())) ++out.nonmanifold_vertices;
  }
  out.components = vertex_components(s.faces, nv).count;
  out.euler = nv - static_cast<int>(undirected.size()) + s.num_faces();
  out.min_angle_deg = s.faces.empty() ? 0 : min_angle;
  out.mean_edge = s.faces.empty() ? 0 : edge_sum / (3.0 * s.num_faces());
  return out;
}

namespace {

// Faces around each vertex, and each vertex's neighbours (both in face order).
struct Adjacency {
  Csr faces;      // per vertex, ascending
  Csr neighbors;  // per vertex
  explicit Adjacency(const Surface& s)
      : faces(vertex_faces(s.faces, s.num_vertices())), neighbors(vertex_neighbours(s.faces, s.num_vertices())) {}
};

// Whether moving vertex v to `to` keeps every face around it close to its current normal
// (turned by less than 60 degrees) and free of slivers (no angle below 5 degrees).
bool move_keeps_faces(const Surface& s, const Adjacency& adj, int v, const Vec3& to) {
  constexpr double kMinCos = 0.5, kMinSin = 0.0872;  // cos 60 degrees, sin 5 degrees
  for (int f : adj.faces[v]) {
    const Tri& t = s.faces[f];
    Vec3 p[3];
    for (int k = 0; k < 3; ++k) p[k] = t[k] == v ? to : s.vertices[t[k]];
    const Vec3 n_old = (s.vertices[t[1]] - s.vertices[t[0]]).cross(s.vertices[t[2]] - s.vertices[t[0]]);
    const Vec3 n_new = (p[1] - p[0]).cross(p[2] - p[0]);
    const double nn = n_new.norm();
    if (n_new.dot(n_old) <= kMinCos * nn * n_old.norm()) return false;
    // sin of an angle = |n| / (product of its two edges); the smallest angle has the smallest sin.
    for (int k = 0; k < 3; ++k) {
      const double e1 = (p[(k + 1) % 3] - p[k]).norm(), e2 = (p[(k + 2) % 3] - p[k]).norm();
      if (nn <= kMinSin * e1 * e2) return false;
    }
  }
  return true;
}

// Moves vertices onto the smooth surface itself (the remesher projects onto its piecewise-
// linear input, which cuts corners by a good part of the grid spacing). Newton steps along the
// field gradient, each at most 0.3 edge; a step that would fold or squeeze a face around the
// vertex is halved, and dropped after three halvings. Unguarded, these steps folded thin
// parts and creases of the finer meshes into themselves: a vertex far off the smooth surface
// moves by more than its edges are long, past its neighbours. Gauss-Seidel over `which` in
// order (deterministic); all vertices when `which` is empty.
void project_onto(Surface& surface, const SkeletonField& field, double edge, const Adjacency& adj,
                  const std::vector<int>& which = {}) {
  const int n = which.empty() ? surface.num_vertices() : static_cast<int>(which.size());
  for (int pass = 0; pass < 3; ++pass) {
    for (int i = 0; i < n; ++i) {
      const int v = which.empty() ? i : which[i];
      Vec3& x = surface.vertices[v];
      const double f = field.value(x);
      if (std::abs(f) < 1e-4 * edge) continue;
      const Vec3 g = field.gradient(x, 1e-5);
      const double g2 = g.squaredNorm();
      if (g2 < 1e-12) continue;
      Vec3 step = f * g / g2;
      if (step.norm() > 0.3 * edge) step *= 0.3 * edge / step.norm();
      for (int halving = 0; halving < 4; ++halving, step *= 0.5)
        if (move_keeps_faces(surface, adj, v, x - step)) {
          x -= step;
          break;
        }
    }
  }
}

// Unfolds the faces that cross others: their vertices and a few rings around them move to the
// mean of their neighbours (umbrella smoothing), then back onto the surface (guarded) in the
// first rounds. Throws InputError if crossings remain after eight rounds.
void untangle(Surface& surface, const SkeletonField& field, double edge, const Adjacency& adj,
              const std::string& family) {
  for (int round = 0;; ++round) {
    const std::vector<int> bad = self_intersecting_faces(surface);
    if (bad.empty()) return;
    if (round == 8)
      throw InputError(family + ": meshing gave " + std::to_string(bad.size()) + " self-intersecting faces");
    std::vector<char> in(surface.vertices.size(), 0);
    std::vector<int> region;
    for (int f : bad)
      for (int v : surface.faces[f])
        if (!in[v]) in[v] = 1, region.push_back(v);
    for (int ring = 0; ring < 1 + round; ++ring) {
      const std::size_t end = region.size();
      for (std::size_t i = 0; i < end; ++i)
        for (int w : adj.neighbors[region[i]])
          if (!in[w]) in[w] = 1, region.push_back(w);
    }
    std::sort(region.begin(), region.end());
    for (int it = 0; it < 3; ++it) {
      std::vector<Vec3> moved(region.size());
      for (std::size_t i = 0; i < region.size(); ++i) {
        Vec3 mean = Vec3::Zero();
        for (int w : adj.neighbors[region[i]]) mean += surface.vertices[w];
        moved[i] = mean / static_cast<double>(adj.neighbors[region[i]].size());
      }
      for (std::size_t i = 0; i < region.size(); ++i) surface.vertices[region[i]] = moved[i];
    }
    // Later rounds leave the smoothed region where it is: projecting it again can rebuild the
    // fold (a tip thinner than the edges), and a region an edge off the surface is harmless.
    if (round < 3) project_onto(surface, field, edge, adj, region);
  }
}

// 1-to-4 midpoint subdivision with the new vertices projected onto the smooth surface: a finer
// mesh's source that follows the smooth surface closely. Remeshing the coarser mesh itself
// left the finer one up to an edge and a half off the surface at thin tips (ears, tail, paws),
// where the coarse faces cut across; projecting from there folded faces into each other.
Surface subdivide_onto(const Surface& s, const SkeletonField& field, double edge) {
  Surface out;
  out.vertices = s.vertices;
  std::unordered_map<std::uint64_t, int> midpoint;
  midpoint.reserve(s.faces.size() * 2);
  const auto mid = [&](int a, int b) {
    auto [it, fresh] = midpoint.emplace(EdgeKey::of(a, b), out.num_vertices());
    if (fresh) out.vertices.push_back(0.5 * (s.vertices[a] + s.vertices[b]));
    return it->second;
  };
  out.faces.reserve(4 * s.faces.size());
  for (const Tri& t : s.faces) {
    const int ab = mid(t[0], t[1]), bc = mid(t[1], t[2]), ca = mid(t[2], t[0]);
    out.faces.push_back({t[0], ab, ca});
    out.faces.push_back({ab, t[1], bc});
    out.faces.push_back({ca, bc, t[2]});
    out.faces.push_back({ab, bc, ca});
  }
  std::vector<int> fresh(out.vertices.size() - s.vertices.size());
  std::iota(fresh.begin(), fresh.end(), s.num_vertices());
  project_onto(out, field, 0.5 * edge, Adjacency(out), fresh);
  return out;
}

double surface_area(const Surface& s) {
  double area = 0;
  for (const Tri& t : s.faces)
    area += 0.5 * (s.vertices[t[1]] - s.vertices[t[0]]).cross(s.vertices[t[2]] - s.vertices[t[0]]).norm();
  return area;
}

void annotate(Creature& c, const SkeletonField& field);

}  // namespace

Creature make_creature(const CreatureParams& params, const MeshingOptions& options) {
  return std::move(make_creature_resolutions(params, {options.target_vertices}, options).front());
}

std::vector<Creature> make_creature_resolutions(const CreatureParams& params, const std::vector<int>& targets,
                                                const MeshingOptions& options) {
  if (targets.empty()) throw InputError("make_creature_resolutions: no target vertex count");
  for (int target : targets)
    if (target < 100 || target > 2000000)
      throw InputError("target vertex count " + std::to_string(target) + " is outside 100..2000000");
  const Skeleton skeleton = build_skeleton(params);
  const SkeletonField field(skeleton, options.blend);

  Vec3 lo, hi;
  skeleton.bounds(lo, hi, 0.05);
  const auto extract = [&](double spacing) {
    Grid grid;
    grid.spacing = spacing;
    grid.origin = lo;
    const Vec3 size = (hi - lo) / spacing;
    grid.nx = static_cast<int>(std::ceil(size.x())) + 2;
    grid.ny = static_cast<int>(std::ceil(size.y())) + 2;
    grid.nz = static_cast<int>(std::ceil(size.z())) + 2;
    return marching_tetrahedra(grid, [&](const Vec3& x) { return field.value(x); });
  };
  // The grid only has to catch the topology and the rough shape (the result is projected onto
  // the smooth surface): a spacing of 1.25 times the thinnest radius (ear tips, wrists) keeps
  // every part, and a coarse grid keeps the remesher's collapsing work small (it dominates the
  // cost). Should a part still break off, a finer grid is tried.
  double thinnest = std::numeric_limits<double>::infinity();
  for (const Bone& bone : skeleton.bones) thinnest = std::min({thinnest, bone.rx0, bone.ry0, bone.rx1, bone.ry1});
  Surface raw = extract(std::clamp(1.25 * thinnest, 0.02, 0.03));
  if (const SurfaceCheck k = check_surface(raw); k.components != 1 || k.euler != 2) raw = extract(0.012);
  const double area = surface_area(raw);

  // Coarsest first; each finer mesh refines the previous one (cheaper than collapsing the
  // dense grid surface again), and is then projected onto the smooth surface.
  std::vector<int> order(targets.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int i, int j) { return targets[i] < targets[j]; });
  std::vector<Creature> out(targets.size());
  const Surface* source = &raw;
  double source_edge = 0;  // 0: the grid surface
  for (int i : order) {
    // CGAL's isotropic meshes of target edge L carry about area / (0.75 L^2) vertices (measured
    // on these creatures: within 5%).
    const double edge = std::sqrt(area / (0.75 * targets[i]));
    Creature& c = out[i];
    c.params = params;
    c.skeleton = skeleton;
    Surface refined;
    bool subdivided = false;
    for (; source_edge > 1.4 * edge; source_edge *= 0.5, subdivided = true) {
      refined = subdivide_onto(*source, field, source_edge);
      source = &refined;
    }
    // A subdivision whose edges are about the target is as isotropic as the coarser mesh and
    // needs no remeshing, which would also fold the thin tips of the finer meshes: CGAL
    // projects its relaxed vertices onto the nearest input face, and around a tip a few edges
    // round that can be a face of the far side.
    if (subdivided && source_edge < 1.2 * edge)
      c.surface = std::move(refined);
    else
      c.surface = isotropic_remesh(*source, edge, options.remesh_iterations);
    const Adjacency adjacency(c.surface);
    project_onto(c.surface, field, edge, adjacency);
    untangle(c.surface, field, edge, adjacency, params.family);
    annotate(c, field);
    source = &c.surface;
    source_edge = edge;
  }
  return out;
}

namespace {

void annotate(Creature& c, const SkeletonField& field) {
  const Surface& s = c.surface;
  const CreatureParams& params = c.params;
  // Labels: the dominant capsule per vertex, a face takes its vertices' majority.
  const int bones = static_cast<int>(c.skeleton.bones.size());
  std::vector<int> vertex_bone(s.vertices.size());
  for (int v = 0; v < s.num_vertices(); ++v) vertex_bone[v] = field.dominant_bone(s.vertices[v]);
  std::vector<int> face_bone(s.faces.size());
  for (int f = 0; f < s.num_faces(); ++f) {
    const Tri& t = s.faces[f];
    const int a = vertex_bone[t[0]], b = vertex_bone[t[1]], d = vertex_bone[t[2]];
    if (a == b || a == d)
      face_bone[f] = a;
    else if (b == d)
      face_bone[f] = b;
    else
      face_bone[f] = field.dominant_bone((s.vertices[t[0]] + s.vertices[t[1]] + s.vertices[t[2]]) / 3.0);
  }
  merge_islands(face_bone, face_neighbors(s), bones);

  c.label_names = family_labels(params.family);
  std::vector<int> bone_label(bones);
  for (int i = 0; i < bones; ++i)
    bone_label[i] = static_cast<int>(std::find(c.label_names.begin(), c.label_names.end(), c.skeleton.bones[i].part) -
                                     c.label_names.begin());
  c.face_label.resize(s.faces.size());
  for (int f = 0; f < s.num_faces(); ++f) c.face_label[f] = bone_label[face_bone[f]];

  // Canonical coordinates: a vertex keeps its dominant bone unless none of its faces carries
  // it (an island merged away), then it takes its faces' most common bone.
  std::vector<std::vector<int>> votes(s.vertices.size());
  for (int f = 0; f < s.num_faces(); ++f)
    for (int v : s.faces[f]) votes[v].push_back(face_bone[f]);
  const Skeleton rest = build_skeleton(template_params(params.family));
  for (const Bone& bone : c.skeleton.bones) {
    c.canonical.bone_names.push_back(bone.name);
    c.canonical.bone_parts.push_back(bone.part);
  }
  c.canonical.vertex.resize(s.vertices.size());
  for (int v = 0; v < s.num_vertices(); ++v) {
    int bone = vertex_bone[v];
    if (std::find(votes[v].begin(), votes[v].end(), bone) == votes[v].end() && !votes[v].empty()) {
      std::vector<int> count(bones, 0);
      for (int b : votes[v]) ++count[b];
      bone = static_cast<int>(std::max_element(count.begin(), count.end()) - count.begin());
    }
    const BoneLocal local = bone_local(c.skeleton.bones[bone], s.vertices[v]);
    CanonicalPoint& p = c.canonical.vertex[v];
    p.bone = bone;
    p.t = local.t;
    p.angle = std::atan2(local.v, local.u);
    p.radial = std::sqrt(local.u * local.u + local.v * local.v);
    p.cap = local.cap;
    p.rest = bone_point(rest.bones[bone], local.t, local.u, local.v, local.cap);
  }

  const SurfaceCheck check = check_surface(s);
  if (!check.closed_manifold() || check.components != 1 || check.euler != 2 || check.degenerate_faces > 0)
    throw InputError(params.family + ": meshing gave an invalid surface (" + std::to_string(check.boundary_edges) +
                     " boundary edges, " + std::to_string(check.components) + " components, Euler characteristic " +
                     std::to_string(check.euler) + ", " + std::to_string(check.degenerate_faces) +
                     " degenerate faces)");
}

}  // namespace

}  // namespace graft::synth
