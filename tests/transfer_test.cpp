#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <random>

#include "core/mesh/io.hpp"
#include "core/mesh/topology.hpp"
#include "core/select/query.hpp"
#include "core/semantic/database.hpp"
#include "core/transfer/seam_cgal.hpp"
#include "core/transfer/swap.hpp"
#include "core/util/error.hpp"
#include "tests/support/test_support.hpp"

namespace graft::transfer {
namespace {

// A sphere with a "head" cap (z > 0.55) and the rest in four labeled quadrants around z: the cap's
// rim is a circle, so geometry alone cannot tell its rotation about z; the quadrants can.
Mesh quadrant_sphere(int sub, bool subdivide_once = false) {
  Surface s = test::icosphere(sub);
  std::vector<int> parent;
  if (subdivide_once) s = test::midpoint_subdivide(s, &parent);
  Mesh m = Mesh::from_surface(s, "quadrants");
  Labels l;
  l.names = {"head", "q0", "q1", "q2", "q3"};
  for (const Tri& t : s.faces) {
    const Vec3 c = (s.vertices[t[0]] + s.vertices[t[1]] + s.vertices[t[2]]) / 3.0;
    if (c.z() > 0.55) {
      l.face.push_back(0);
    } else {
      const double a = std::atan2(c.y(), c.x()) + M_PI;  // 0..2pi
      l.face.push_back(1 + std::min(3, static_cast<int>(a / (M_PI / 2))));
    }
  }
  m.set_labels(l);
  return m;
}

Mesh moved(const Mesh& m, const Eigen::Matrix3d& r, const Vec3& t) {
  Surface s = m.to_surface();
  for (auto& p : s.vertices) p = r * p + t;
  Mesh out = Mesh::from_surface(s, m.origin + " moved");
  out.set_labels(m.labels());
  return out;
}

// Two meshes indexed in one label space with heat descriptors (fast; exactness is not the point).
using test::index_pair;

std::vector<int> label_vertices(const Mesh& m, const std::string& name) {
  const int l = m.labels().find(name);
  EXPECT_GE(l, 0) << name;
  return l < 0 ? std::vector<int>{} : m.label_vertices(l);
}

// Connected patches (faces joined across edges) per label key.
std::map<std::string, int> label_patches(const Mesh& m) {
  std::map<std::string, int> out;
  if (!m.has_labels()) return out;
  const TriMesh& tri = m.tri();
  std::vector<char> seen(m.num_faces(), 0);
  for (int f = 0; f < m.num_faces(); ++f) {
    if (seen[f]) continue;
    const int l = m.face_label(f);
    ++out[l < 0 ? std::string("(none)") : label_key(m.label_names()[l])];
    std::vector<int> stack{f};
    seen[f] = 1;
    while (!stack.empty()) {
      const int g = stack.back();
      stack.pop_back();
      for (auto h : tri.ff_range(TriMesh::FaceHandle(g))) {
        if (!seen[h.idx()] && m.face_label(h.idx()) == l) {
          seen[h.idx()] = 1;
          stack.push_back(h.idx());
        }
      }
    }
  }
  return out;
}

// One closed manifold labeled surface whose seam loops end within `gap` of the input's bounding
// diagonal of each other after the soft ICP.
void expect_clean(const Mesh& input, const SwapResult& r, const std::string& what, double gap) {
  const SurfaceCheck c = check_surface(r.mesh);
  EXPECT_EQ(c.components, 1) << what;
  EXPECT_EQ(c.boundary_loops, 0) << what;
  EXPECT_TRUE(c.manifold) << what;
  EXPECT_EQ(c.self_intersections, 0) << what;
  EXPECT_TRUE(r.mesh.has_labels()) << what;
  EXPECT_LT(r.report.max_gap, gap * bounding_diagonal(input)) << what;
}

// quadrant_sphere with its head drawn out into a cone-like dome (apex at z = 1.6 instead of 1)
// above z = 0.6, so that its rim (z = 0.55) fits the plain sphere's hole and the new part is
// told from the removed one by its shape alone.
Mesh domed_quadrant_sphere(int sub) {
  const Mesh plain = quadrant_sphere(sub, true);
  Surface s = plain.to_surface();
  for (auto& p : s.vertices)
    if (p.z() > 0.6) p.z() = 0.6 + 2.5 * (p.z() - 0.6);
  Mesh out = Mesh::from_surface(s, "domed");
  out.set_labels(plain.labels());
  return out;
}

std::vector<Vec3> points(const Mesh& m) {
  const Surface s = m.to_surface();
  return s.vertices;
}

double nearest(const std::vector<Vec3>& cloud, const Vec3& p) {
  double best = std::numeric_limits<double>::infinity();
  for (const Vec3& q : cloud) best = std::min(best, (q - p).norm());
  return best;
}

TEST(TransferBridge, JoinsTwoFacingLoopsIntoOneManifoldTube) {
  // Two circles of different vertex counts, oriented as the boundaries of a tube's two halves.
  std::vector<Vec3> pos;
  std::vector<int> a, b;
  for (int i = 0; i < 12; ++i) {
    const double t = 2 * M_PI * i / 12;
    a.push_back(static_cast<int>(pos.size()));
    pos.emplace_back(std::cos(t), std::sin(t), 0.0);
  }
  for (int i = 0; i < 7; ++i) {
    const double t = -2 * M_PI * i / 7;
    b.push_back(static_cast<int>(pos.size()));
    pos.emplace_back(std::cos(t), std::sin(t), 0.2);
  }
  const auto strip = bridge_loops(a, b, pos);
  EXPECT_EQ(strip.size(), 19u);
  Surface s;
  s.vertices = pos;
  s.faces = strip;
  const Mesh m = Mesh::from_surface(s, "strip");
  EXPECT_EQ(boundary_loops(m).size(), 2u);
}

// Two unit icospheres side by side; in each, some vertices pushed far enough that faces cross.
Surface crossed_spheres(int pushed_a, int pushed_b, unsigned seed, std::vector<char>* in_b) {
  const Surface one = test::icosphere(3);
  Surface s;
  in_b->clear();
  for (int k = 0; k < 2; ++k) {
    const int offset = static_cast<int>(s.vertices.size());
    for (const Vec3& p : one.vertices) s.vertices.push_back(p + Vec3(4.0 * k, 0, 0));
    for (const Tri& t : one.faces) {
      s.faces.push_back({t[0] + offset, t[1] + offset, t[2] + offset});
      in_b->push_back(static_cast<char>(k));
    }
  }
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> pick(0, static_cast<int>(one.vertices.size()) - 1);
  std::uniform_real_distribution<double> u(-0.6, 0.6);
  for (int k = 0; k < 2; ++k) {
    for (int i = 0; i < (k == 0 ? pushed_a : pushed_b); ++i) {
      const int v = pick(rng) + k * static_cast<int>(one.vertices.size());
      s.vertices[v] += Vec3(u(rng), u(rng), u(rng));
    }
  }
  return s;
}

TEST(TransferCheck, LocalSelfIntersectionCountIsTheWholeCountOfPairsWithAChangedFace) {
  for (unsigned seed = 1; seed <= 4; ++seed) {
    std::vector<char> in_b;
    // Sphere A intersection-free, sphere B crossing itself: B's faces changed.
    Surface s = crossed_spheres(0, 30, seed, &in_b);
    const int whole = count_self_intersections(s);
    EXPECT_GT(whole, 0) << seed;
    std::vector<char> all(s.faces.size(), 1), none(s.faces.size(), 0);
    EXPECT_EQ(count_self_intersections(s, all), whole) << seed;
    EXPECT_EQ(count_self_intersections(s, none), 0) << seed;
    EXPECT_EQ(count_self_intersections(s, in_b), whole) << seed;
    // Only the faces touching a moved vertex marked: the rest of B is where it was on the
    // (intersection-free) sphere, so every pair is still found.
    const Surface base = crossed_spheres(0, 0, seed, &in_b);
    std::vector<char> moved(s.faces.size(), 0);
    int n_moved = 0;
    for (std::size_t f = 0; f < s.faces.size(); ++f) {
      for (int v : s.faces[f]) moved[f] = moved[f] || s.vertices[v] != base.vertices[v];
      n_moved += moved[f];
    }
    EXPECT_LT(n_moved, static_cast<int>(s.faces.size()) / 4) << seed;
    EXPECT_EQ(count_self_intersections(s, moved), whole) << seed;
    // Both spheres crossing themselves, only B marked: A's own pairs are not counted.
    Surface both = crossed_spheres(30, 30, seed + 100, &in_b);
    const int total = count_self_intersections(both);
    std::vector<char> in_a(in_b.size());
    for (std::size_t f = 0; f < in_b.size(); ++f) in_a[f] = !in_b[f];
    const int a = count_self_intersections(both, in_a), b = count_self_intersections(both, in_b);
    EXPECT_GT(a, 0) << seed;
    EXPECT_GT(b, 0) << seed;
    EXPECT_EQ(a + b, total) << seed;  // the spheres are 2 apart, pushes under 1.1: no pair across them
  }
}

// The count with groups leaves out exactly the pairs of two faces of one group: checked against
// every crossing pair CGAL reports, with some faces ungrouped and the rest in three groups.
TEST(TransferCheck, GroupedCountLeavesOutExactlyThePairsWithinOneGroup) {
  for (unsigned seed = 1; seed <= 4; ++seed) {
    std::vector<char> in_b;
    const Surface both = crossed_spheres(30, 30, seed + 200, &in_b);
    const std::vector<std::pair<int, int>> pairs = self_intersecting_pairs(both);
    ASSERT_EQ(static_cast<int>(pairs.size()), count_self_intersections(both)) << seed;
    const std::vector<char> all(both.faces.size(), 1);
    const std::vector<char>* const which[] = {&all, &in_b};
    for (const std::vector<char>* changed : which) {
      std::vector<int> group(both.faces.size(), -1);
      for (std::size_t f = 0; f < group.size(); ++f) {
        if ((*changed)[f] && f % 4 != 3) group[f] = static_cast<int>(f % 3);
      }
      int expected = 0, within = 0;
      for (const auto& [a, b] : pairs) {
        if (!(*changed)[a] && !(*changed)[b]) continue;
        if (group[a] >= 0 && group[a] == group[b]) {
          ++within;
        } else {
          ++expected;
        }
      }
      EXPECT_GT(within, 0) << seed;  // the groups do leave pairs out
      EXPECT_GT(expected, 0) << seed;
      std::vector<int> faces;
      EXPECT_EQ(count_self_intersections(both, *changed, group, &faces), expected) << seed;
      // The faces listed are those of the pairs counted.
      std::vector<int> want;
      for (const auto& [a, b] : pairs) {
        if (((*changed)[a] || (*changed)[b]) && !(group[a] >= 0 && group[a] == group[b])) {
          want.push_back(a);
          want.push_back(b);
        }
      }
      std::sort(want.begin(), want.end());
      want.erase(std::unique(want.begin(), want.end()), want.end());
      EXPECT_EQ(faces, want) << seed;
      // No groups: every pair with a changed face.
      EXPECT_EQ(count_self_intersections(both, *changed, std::vector<int>{}), expected + within) << seed;
    }
  }
}

TEST(TransferCut, OneHolePerComponentAndClearErrors) {
  const Mesh m = quadrant_sphere(3);
  const Cut cut = cut_selection(m, label_vertices(m, "head"));
  ASSERT_EQ(cut.holes.size(), 1u);
  EXPECT_EQ(boundary_loops(kept_mesh(cut)).size(), 1u);
  // Two caps: two holes.
  std::vector<int> caps;
  const Surface s = m.to_surface();
  for (int v = 0; v < s.num_vertices(); ++v) {
    if (std::abs(s.vertices[v].z()) > 0.8) caps.push_back(v);
  }
  EXPECT_EQ(cut_selection(m, caps).holes.size(), 2u);
  EXPECT_THROW(cut_selection(m, {}), InputError);
  std::vector<int> all(m.num_vertices());
  for (int v = 0; v < m.num_vertices(); ++v) all[v] = v;
  EXPECT_THROW(cut_selection(m, all), InputError);
  // An open mesh: the sphere without its head; a selection reaching the open rim is refused.
  const Mesh open = kept_mesh(cut);
  const auto rim = boundary_loops(open)[0];
  EXPECT_THROW(cut_selection(open, {rim[0]}), InputError);
  EXPECT_THROW(extract_patches(m, {}), InputError);
}

// METHOD §3 / Fig. 4: the semantic correspondence recovers the rotation that geometry alone
// cannot see (a circular rim), here with a known rigid motion, also across resolutions.
TEST(TransferAlign, SemanticAlignmentIsNotWorseThanGeometricWithKnownMotion) {
  for (bool finer : {false, true}) {
    const Mesh input = quadrant_sphere(3);
    const Eigen::Matrix3d rot = Eigen::AngleAxisd(1.0, Vec3(0.2, 0.1, 1.0).normalized()).toRotationMatrix();
    const Vec3 shift(0.7, -0.4, 0.3);
    const Mesh target = moved(quadrant_sphere(3, finer), rot, shift);
    auto p = index_pair(input, target);
    const Features fi = compute_features(input, p->da());
    const Features ft = compute_features(target, p->db_());
    const Cut cut = cut_selection(input, label_vertices(input, "head"));
    const auto patches = extract_patches(target, grow_region(target, label_vertices(target, "head"), 0.3));
    ASSERT_EQ(patches.size(), 1u);
    double err[2][2];
    for (int variant = 0; variant < 2; ++variant) {
      AlignOptions o;
      if (variant == 1) o.weights = MatchWeights::geometric();
      if (variant == 1) o.ring = 0;
      const Alignment al = align_patch(fi, cut, 0, ft, patches[0], o);
      // The true motion target -> input is the inverse of (rot, shift).
      const Eigen::Matrix3d d = al.transform.rotation * rot;
      err[variant][0] = Eigen::AngleAxisd(d).angle();
      const Vec3 c = cut.holes[0].centroid;
      err[variant][1] = (al.transform.apply(rot * c + shift) - c).norm();
    }
    std::printf("[%s] rotation error: semantic %.4f rad, geometric %.4f rad; translation error: %.4f vs %.4f\n",
                finer ? "4x finer target" : "same resolution", err[0][0], err[1][0], err[0][1], err[1][1]);
    EXPECT_LE(err[0][0], err[1][0] + 1e-3);
    EXPECT_LE(err[0][1], err[1][1] + 1e-3);
    EXPECT_LT(err[0][0], 0.15);
  }
}

TEST(TransferSwap, SphereHeadSwapIsOneCleanLabeledSurface) {
  const Mesh input = quadrant_sphere(3);
  const Mesh target =
      moved(quadrant_sphere(3, true), Eigen::AngleAxisd(0.5, Vec3::UnitZ()).toRotationMatrix(), Vec3(2, 0, 0));
  auto p = index_pair(input, target);
  const auto r =
      swap_region(input, p->da(), label_vertices(input, "head"), target, p->db_(), label_vertices(target, "head"));
  expect_clean(input, r, "sphere", 0.05);  // as for PSB swaps; 0.073 of 3.46 measured
  EXPECT_EQ(r.report.components, 1);
  EXPECT_LT(r.report.max_gap, 0.1);
  // Labels: the head came from the target and is still called head.
  EXPECT_GE(r.mesh.labels().find("head"), 0);
}

// The donor's geometry arrives and the removed part is gone: the plain sphere's head swapped for
// a domed one (moved away and turned), measured against the donor's head carried by the
// alignment the swap reports.
TEST(TransferSwap, TheDonorsPartReplacesTheRemovedOne) {
  const Mesh input = quadrant_sphere(3);
  const Eigen::Matrix3d rot = Eigen::AngleAxisd(0.5, Vec3::UnitZ()).toRotationMatrix();
  const Vec3 shift(2, 0, 0);
  const Mesh target = moved(domed_quadrant_sphere(3), rot, shift);
  auto p = index_pair(input, target);
  const auto r =
      swap_region(input, p->da(), label_vertices(input, "head"), target, p->db_(), label_vertices(target, "head"));
  // The donor's patch is cut at the ring Eq. 5-6 choose, up the dome where its loop is narrower
  // than the hole's: 0.24 of 3.46 measured.
  expect_clean(input, r, "domed head", 0.1);
  ASSERT_EQ(r.report.alignments.size(), 1u);
  const Similarity& to_input = r.report.alignments[0].transform;
  // The donor's head faces' vertices, in the input's frame.
  const Surface ts = target.to_surface();
  std::vector<Vec3> donor;
  const int target_head = target.labels().find("head");
  for (int f = 0; f < target.num_faces(); ++f)
    if (target.face_label(f) == target_head)
      for (int v : ts.faces[f]) donor.push_back(to_input.apply(ts.vertices[v]));
  const std::vector<Vec3> result = points(r.mesh);
  // The dome's apex (z = 1.6 before the motion) is in the result, where the alignment puts it,
  // and 0.6 above the plain sphere's.
  const Vec3 apex = to_input.apply(rot * Vec3(0, 0, 1.6) + shift);
  const double apex_gap = nearest(result, apex);
  // The plain sphere's top is gone: nothing of the result near it (the dome passes 0.4 away).
  const double old_top_gap = nearest(result, Vec3(0, 0, 1));
  // The new head: every head-labeled vertex of the result lies on the carried donor head, but
  // near the seam, which the soft ICP and the re-meshing move.
  const Surface rs = r.mesh.to_surface();
  const int head = r.mesh.labels().find("head");
  ASSERT_GE(head, 0);
  std::vector<double> gaps;
  for (int f = 0; f < r.mesh.num_faces(); ++f)
    if (r.mesh.face_label(f) == head)
      for (int v : rs.faces[f])
        if (rs.vertices[v].z() > 0.8) gaps.push_back(nearest(donor, rs.vertices[v]));
  ASSERT_GT(gaps.size(), 20u);
  std::sort(gaps.begin(), gaps.end());
  const double gap_max = gaps.back();
  std::printf(
      "[domed head] apex %.4f from the donor's, old top %.3f from the result, new head vertices above "
      "z = 0.8: %zu, max %.4f from the donor's head (scale %.3f)\n",
      apex_gap, old_top_gap, gaps.size(), gap_max, to_input.scale);
  EXPECT_LT(apex_gap, 0.02);
  EXPECT_GT(apex.z(), 1.5);
  EXPECT_GT(old_top_gap, 0.3);
  EXPECT_LT(gap_max, 0.02);
}

struct PsbCase {
  const char* name;
  const char* input;
  const char* input_label;
  const char* target;
  const char* target_label;
  int holes;
};

// The swap of one PSB case: labeled regions, descriptors of both meshes.
SwapResult swap_psb_case(const Mesh& input, const Mesh& target, const PsbCase& c) {
  auto p = index_pair(input, target);
  return swap_region(input, p->da(), label_vertices(input, c.input_label), target, p->db_(),
                     label_vertices(target, c.target_label));
}

// One closed manifold component that intersects itself no more than its inputs did (some PSB
// meshes do already: fingers, touching legs; a transfer must add none), with a small seam gap.
void expect_one_clean_surface(const Mesh& input, const Mesh& target, const SwapResult& r, const PsbCase& c) {
  const int before = check_surface(input).self_intersections + check_surface(target).self_intersections;
  const SurfaceCheck check = check_surface(r.mesh);
  std::printf("[%s] self-intersections: result %d, inputs %d\n", c.name, check.self_intersections, before);
  EXPECT_EQ(check.components, 1) << c.name;
  EXPECT_EQ(check.boundary_loops, 0) << c.name;
  EXPECT_TRUE(check.manifold) << c.name;
  EXPECT_LE(check.self_intersections, before) << c.name;
  // fuse counts the pairs with a face it made or moved; with clean inputs that is every pair.
  if (before == 0) {
    EXPECT_EQ(r.report.self_intersections, check.self_intersections) << c.name;
  }
  EXPECT_LT(r.report.max_gap, 0.05 * bounding_diagonal(input)) << c.name;
}

TEST(TransferSwap, PsbSwapsAreOneManifoldClosedSurfaceWithoutSelfIntersections) {
  const auto psb = test::psb_dir();
  if (psb.empty()) GTEST_SKIP() << "no PSB data";
  // Human/3 as the hand donor on Human/9 and Human/5's hands on Human/17, which used to fold:
  // TransferSwap.NewPartLiesOnTheRemovedPartsSide.
  const PsbCase cases[] = {
      {"human head", "Human/3.off", "head", "Human/15.off", "head", 1},
      {"human hands", "Human/3.off", "hand", "Human/15.off", "hand", 2},
      {"teddy head onto human", "Human/3.off", "head", "Teddy/175.off", "head", 1},
      {"fourleg legs", "FourLeg/397.off", "leg", "FourLeg/399.off", "leg", 3},
  };
  for (const auto& c : cases) {
    const Mesh input = load_mesh(psb / c.input);
    const Mesh target = load_mesh(psb / c.target);
    const auto r = swap_psb_case(input, target, c);
    std::printf("[%s] %d holes, %d vertices, max gap %.4g (bbox %.3g), align %.1f ms, fuse %.1f ms\n", c.name,
                r.report.components, r.mesh.num_vertices(), r.report.max_gap, bounding_diagonal(input),
                r.report.align_ms, r.report.fuse_ms);
    EXPECT_EQ(r.report.components, c.holes) << c.name;
    expect_one_clean_surface(input, target, r, c);
    // Labels do not speckle along the seam: no label has more patches than the two inputs give
    // it plus one per hole.
    const auto in_p = label_patches(input), tg_p = label_patches(target);
    for (const auto& [name, count] : label_patches(r.mesh)) {
      const int allowed =
          (in_p.count(name) ? in_p.at(name) : 0) + (tg_p.count(name) ? tg_p.at(name) : 0) + r.report.components;
      EXPECT_LE(count, allowed) << c.name << ": label " << name;
    }
    // Seam smoothness is measured.
    EXPECT_GT(r.report.seam_mean_dihedral_deg, 0.0) << c.name;
    EXPECT_LE(r.report.seam_mean_dihedral_deg, r.report.seam_max_dihedral_deg) << c.name;
    std::printf("[%s] seam dihedral mean %.1f max %.1f deg (rest of the surface %.1f)\n", c.name,
                r.report.seam_mean_dihedral_deg, r.report.seam_max_dihedral_deg, r.report.mean_dihedral_deg);
  }
}

// What the seam band and CGAL's repair leave is re-meshed round the crossings. Octopus/129's eight
// legs on Octopus/127 (the benchmark's test swap, every leg label painted, the donor's legs): the
// first try's band leaves crossings in funnels into the narrow new legs that CGAL's repair only
// partly removes; re-meshing the crossing faces and their rings removes most of the rest (with
// the step switched off more are left, so the test shows what it guards). The result stays one
// closed manifold surface, and the report's count is the whole surface's (both inputs are clean).
TEST(TransferSwap, WhatTheRepairLeavesIsReMeshedRoundTheCrossings) {
  const auto psb = test::psb_dir();
  if (psb.empty()) GTEST_SKIP() << "no PSB data";
  const Mesh input = load_mesh(psb / "Octopus/127.off");
  const Mesh target = load_mesh(psb / "Octopus/129.off");
  auto p = index_pair(input, target);
  SwapOptions o;
  o.retries = 0;  // the first try alone: the step works within each try
  auto swap = [&] {
    return swap_region(input, p->da(), label_vertices(input, "leg"), target, p->db_(), label_vertices(target, "leg"),
                       o);
  };
  o.fuse.remesh_crossings = false;
  const SwapResult repaired_only = swap();
  o.fuse.remesh_crossings = true;
  const SwapResult remeshed = swap();
  std::printf("[octopus legs] crossing pairs made: repair alone %d, re-meshed round them %d\n",
              repaired_only.report.made_self_intersections(), remeshed.report.made_self_intersections());
  ASSERT_EQ(remeshed.report.components, 8);
  EXPECT_GT(repaired_only.report.made_self_intersections(), 0) << "the repair alone no longer leaves crossings here";
  EXPECT_LT(2 * remeshed.report.made_self_intersections(), repaired_only.report.made_self_intersections());
  const SurfaceCheck check = check_surface(remeshed.mesh);
  EXPECT_EQ(check.components, 1);
  EXPECT_EQ(check.boundary_loops, 0);
  EXPECT_TRUE(check.manifold);
  EXPECT_EQ(check.self_intersections, remeshed.report.self_intersections);
}

// The new part replaces the removed one, so it must lie on the removed part's side of the hole
// loop. A hand on a forearm loop fits as well turned over (a tube's rim and a ring match either
// way round, normals included): Human/5's hands on Human/17 (the benchmark's case) used to land
// inside the forearm, 561 intersecting face pairs after the widest seam re-meshing.
TEST(TransferSwap, NewPartLiesOnTheRemovedPartsSide) {
  const auto psb = test::psb_dir();
  if (psb.empty()) GTEST_SKIP() << "no PSB data";
  const PsbCase cases[] = {
      {"human hands 17 <- 5", "Human/17.off", "hand", "Human/5.off", "hand", 2},
      {"human hands 9 <- 3", "Human/9.off", "hand", "Human/3.off", "hand", 2},
      {"human head 17 <- 19", "Human/17.off", "head", "Human/19.off", "head", 1},
  };
  for (const auto& c : cases) {
    const Mesh input = load_mesh(psb / c.input);
    const Mesh target = load_mesh(psb / c.target);
    const auto r = swap_psb_case(input, target, c);
    ASSERT_EQ(r.report.components, c.holes) << c.name;
    for (const Alignment& a : r.report.alignments) {
      std::printf("[%s] ring %d, side %.3f loop radii%s\n", c.name, a.ring, a.side, a.turned ? " (turned)" : "");
      EXPECT_GT(a.side, 0.0) << c.name;
    }
    expect_one_clean_surface(input, target, r, c);
  }
}

}  // namespace
}  // namespace graft::transfer
