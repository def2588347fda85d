// core/synth: skeleton, field, marching tetrahedra, creatures, canonical coordinates.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <set>

#include "core/synth/creature.hpp"
#include "core/synth/marching_tetrahedra.hpp"
#include "core/synth/remesh.hpp"
#include "core/util/error.hpp"
#include "tests/support/test_support.hpp"

namespace graft::synth {
namespace {

double area_of(const Surface& s) {
  double a = 0;
  for (const Tri& t : s.faces)
    a += 0.5 * (s.vertices[t[1]] - s.vertices[t[0]]).cross(s.vertices[t[2]] - s.vertices[t[0]]).norm();
  return a;
}

// Faces of `label` split into edge-connected patches: the patch count.
int label_patches(const Surface& s, const std::vector<int>& face_label, int label) {
  std::map<std::pair<int, int>, std::vector<int>> edge_faces;
  for (int f = 0; f < s.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = s.faces[f][k], b = s.faces[f][(k + 1) % 3];
      edge_faces[{std::min(a, b), std::max(a, b)}].push_back(f);
    }
  std::vector<int> comp(s.faces.size(), -1);
  int patches = 0;
  for (int f = 0; f < s.num_faces(); ++f) {
    if (face_label[f] != label || comp[f] >= 0) continue;
    std::vector<int> stack{f};
    comp[f] = patches;
    while (!stack.empty()) {
      const int g = stack.back();
      stack.pop_back();
      for (int k = 0; k < 3; ++k) {
        const int a = s.faces[g][k], b = s.faces[g][(k + 1) % 3];
        for (int h : edge_faces[{std::min(a, b), std::max(a, b)}])
          if (comp[h] < 0 && face_label[h] == label) {
            comp[h] = patches;
            stack.push_back(h);
          }
      }
    }
    ++patches;
  }
  return patches;
}

TEST(SynthSkeleton, BoneLocalAndBonePointAreInverse) {
  const Skeleton sk = build_skeleton(template_params("quadruped"));
  for (const Bone& bone : sk.bones) {
    for (const Vec3& offset : {Vec3(0.01, 0.02, 0.03), Vec3(-0.05, 0.0, 0.01), Vec3(0.0, -0.02, -0.04)}) {
      const Vec3 x = 0.5 * (bone.a + bone.b) + offset;
      const BoneLocal l = bone_local(bone, x);
      EXPECT_LT((bone_point(bone, l.t, l.u, l.v, l.cap) - x).norm(), 1e-12) << bone.name;
    }
  }
}

TEST(SynthSkeleton, FitsTheUnitBoxAndFamiliesHaveTheirLabels) {
  for (const std::string& family : families()) {
    const Skeleton sk = build_skeleton(template_params(family));
    Vec3 lo, hi;
    sk.bounds(lo, hi, 0.0);
    EXPECT_NEAR((hi - lo).maxCoeff(), 1.8, 1e-9);
    EXPECT_LT(hi.cwiseAbs().maxCoeff(), 0.91);
    EXPECT_LT(lo.cwiseAbs().maxCoeff(), 0.91);
    std::set<std::string> parts;
    for (const Bone& b : sk.bones) parts.insert(b.part);
    const auto& labels = family_labels(family);
    EXPECT_EQ(parts, std::set<std::string>(labels.begin(), labels.end()));
  }
  EXPECT_EQ(family_labels("biped").size(), 8u);
  EXPECT_EQ(family_labels("quadruped").size(), 6u);
  EXPECT_THROW(family_labels("octopus"), InputError);
}

TEST(SynthMarchingTetrahedra, SphereIsClosedGenusZeroWithTheRightArea) {
  Grid grid;
  grid.spacing = 0.05;
  grid.origin = Vec3::Constant(-0.6);
  grid.nx = grid.ny = grid.nz = 25;
  const Surface s = marching_tetrahedra(grid, [](const Vec3& x) { return x.norm() - 0.5; });
  const SurfaceCheck k = check_surface(s);
  EXPECT_TRUE(k.closed_manifold());
  EXPECT_EQ(k.components, 1);
  EXPECT_EQ(k.euler, 2);
  EXPECT_NEAR(area_of(s), 4 * M_PI * 0.25, 0.03 * 4 * M_PI * 0.25);
  // Outward orientation: the signed volume is positive.
  double volume = 0;
  for (const Tri& t : s.faces) volume += s.vertices[t[0]].dot(s.vertices[t[1]].cross(s.vertices[t[2]])) / 6;
  EXPECT_NEAR(volume, 4.0 / 3.0 * M_PI * 0.125, 0.05 * 4.0 / 3.0 * M_PI * 0.125);
}

class SynthFamily : public ::testing::TestWithParam<std::string> {};

TEST_P(SynthFamily, CreaturesAreCleanLabeledManifolds) {
  const std::string family = GetParam();
  Rng rng(11);
  for (int i = 0; i < 3; ++i) {
    const CreatureParams p = random_valid_params(family, rng);
    MeshingOptions opt;
    opt.target_vertices = 1800 + 300 * i;
    const Creature c = make_creature(p, opt);
    const Surface& s = c.surface;
    SCOPED_TRACE(family + " #" + std::to_string(i));
    const SurfaceCheck k = check_surface(s);
    EXPECT_TRUE(k.closed_manifold()) << k.boundary_edges << " " << k.nonmanifold_edges << " " << k.nonmanifold_vertices;
    EXPECT_EQ(k.components, 1);
    EXPECT_EQ(k.euler, 2);
    EXPECT_EQ(k.degenerate_faces, 0);
    EXPECT_GT(k.min_angle_deg, 10.0);
    EXPECT_EQ(count_self_intersections(s), 0);
    EXPECT_NEAR(s.num_vertices(), opt.target_vertices, 0.15 * opt.target_vertices);
    for (const Vec3& x : s.vertices) EXPECT_LT(x.cwiseAbs().maxCoeff(), 1.0);

    // Every face labeled; every label present; each bone one patch.
    ASSERT_EQ(c.face_label.size(), s.faces.size());
    EXPECT_EQ(c.label_names, family_labels(family));
    std::vector<int> faces_per_label(c.label_names.size(), 0);
    for (int l : c.face_label) {
      ASSERT_GE(l, 0);
      ASSERT_LT(l, static_cast<int>(c.label_names.size()));
      ++faces_per_label[l];
    }
    for (std::size_t l = 0; l < c.label_names.size(); ++l) {
      EXPECT_GT(faces_per_label[l], 10) << c.label_names[l];
      int bones = 0;
      for (const Bone& b : c.skeleton.bones) bones += b.part == c.label_names[l];
      EXPECT_LE(label_patches(s, c.face_label, static_cast<int>(l)), bones) << c.label_names[l];
    }

    // Canonical coordinates: one row per vertex, in range, consistent with the face labels.
    ASSERT_EQ(c.canonical.vertex.size(), s.vertices.size());
    std::vector<std::set<int>> vertex_labels(s.vertices.size());
    for (int f = 0; f < s.num_faces(); ++f)
      for (int v : s.faces[f]) vertex_labels[v].insert(c.face_label[f]);
    int agree = 0;
    for (int v = 0; v < s.num_vertices(); ++v) {
      const CanonicalPoint& q = c.canonical.vertex[v];
      ASSERT_GE(q.bone, 0);
      ASSERT_LT(q.bone, static_cast<int>(c.canonical.bone_names.size()));
      EXPECT_GE(q.t, 0.0);
      EXPECT_LE(q.t, 1.0);
      EXPECT_LE(std::abs(q.angle), M_PI + 1e-12);
      const int label =
          static_cast<int>(std::find(c.label_names.begin(), c.label_names.end(), c.canonical.bone_parts[q.bone]) -
                           c.label_names.begin());
      agree += vertex_labels[v].count(label) > 0;
    }
    EXPECT_EQ(agree, s.num_vertices());
  }
}

TEST_P(SynthFamily, SameParametersGiveIdenticalMeshes) {
  Rng a(5), b(5);
  const CreatureParams pa = random_valid_params(GetParam(), a), pb = random_valid_params(GetParam(), b);
  const Creature ca = make_creature(pa), cb = make_creature(pb);
  ASSERT_EQ(ca.surface.vertices.size(), cb.surface.vertices.size());
  ASSERT_EQ(ca.surface.faces, cb.surface.faces);
  for (std::size_t v = 0; v < ca.surface.vertices.size(); ++v)
    ASSERT_EQ(ca.surface.vertices[v], cb.surface.vertices[v]);
  EXPECT_EQ(ca.face_label, cb.face_label);
  EXPECT_EQ(canonical_csv(ca.canonical), canonical_csv(cb.canonical));
}

TEST_P(SynthFamily, TwoResolutionsOfOneCreatureCorrespond) {
  Rng rng(21);
  const CreatureParams p = random_valid_params(GetParam(), rng);
  const std::vector<Creature> c = make_creature_resolutions(p, {2000, 8000});
  const Creature &lo = c[0], &hi = c[1];
  EXPECT_NEAR(lo.surface.num_vertices(), 2000, 300);
  EXPECT_NEAR(hi.surface.num_vertices(), 8000, 1200);
  EXPECT_EQ(lo.label_names, hi.label_names);
  EXPECT_EQ(lo.canonical.bone_names, hi.canonical.bone_names);
  // Both meshes approximate one surface: similar area.
  EXPECT_NEAR(area_of(hi.surface), area_of(lo.surface), 0.02 * area_of(lo.surface));

  const double edge_lo = check_surface(lo.surface).mean_edge;
  const std::vector<int> nearest = nearest_canonical(lo.canonical, hi.canonical);
  std::vector<double> gap;
  for (int v = 0; v < hi.surface.num_vertices(); ++v) {
    ASSERT_GE(nearest[v], 0);
    gap.push_back((lo.surface.vertices[nearest[v]] - hi.surface.vertices[v]).norm());
  }
  std::sort(gap.begin(), gap.end());
  double mean = 0;
  for (double g : gap) mean += g / gap.size();
  EXPECT_LT(mean, 0.6 * edge_lo);
  EXPECT_LT(gap[gap.size() * 99 / 100], 1.5 * edge_lo);
  EXPECT_LT(gap.back(), 4.0 * edge_lo);

  // A region mapped across resolutions covers about the same area.
  std::vector<int> region;
  for (int v = 0; v < lo.surface.num_vertices(); ++v)
    if (lo.canonical.bone_parts[lo.canonical.vertex[v].bone] == "head") region.push_back(v);
  const std::vector<int> mapped = map_vertex_set(lo.canonical, region, hi.canonical);
  EXPECT_NEAR(static_cast<double>(mapped.size()) / hi.surface.num_vertices(),
              static_cast<double>(region.size()) / lo.surface.num_vertices(), 0.01);
}

INSTANTIATE_TEST_SUITE_P(Synth, SynthFamily, ::testing::Values("biped", "quadruped"));

TEST(SynthCanonical, MapsPartsBetweenDifferentCreatures) {
  Rng rng(3);
  const Creature a = make_creature(random_valid_params("biped", rng));
  const Creature b = make_creature(random_valid_params("biped", rng));
  // The upper half of the left upper arm on one creature...
  std::vector<int> sel;
  for (int v = 0; v < a.surface.num_vertices(); ++v) {
    const CanonicalPoint& q = a.canonical.vertex[v];
    if (a.canonical.bone_names[q.bone] == "upperarm_l" && q.t < 0.5) sel.push_back(v);
  }
  ASSERT_GT(sel.size(), 20u);
  const std::vector<int> mapped = map_vertex_set(a.canonical, sel, b.canonical);
  ASSERT_GT(mapped.size(), 20u);
  // ... is the upper half of the left upper arm on the other.
  for (int v : mapped) {
    const CanonicalPoint& q = b.canonical.vertex[v];
    EXPECT_EQ(b.canonical.bone_names[q.bone], "upperarm_l");
    EXPECT_LT(q.t, 0.6);
  }
  EXPECT_THROW(map_vertex_set(a.canonical, {a.surface.num_vertices()}, b.canonical), InputError);
}

TEST(SynthCanonical, CsvRoundTrips) {
  const Creature c = make_creature(template_params("quadruped"));
  const std::string csv = canonical_csv(c.canonical);
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "bone,bone_name,part,t,angle,radial,cap,rest_x,rest_y,rest_z");
  const auto dir = test::temp_dir("synth_canonical_csv");
  test::write_file(dir / "x_canonical.csv", csv);
  const CanonicalCoords back = read_canonical_csv(dir / "x_canonical.csv");
  ASSERT_EQ(back.vertex.size(), c.canonical.vertex.size());
  for (std::size_t v = 0; v < back.vertex.size(); ++v) {
    EXPECT_EQ(back.vertex[v].bone, c.canonical.vertex[v].bone);
    EXPECT_NEAR(back.vertex[v].t, c.canonical.vertex[v].t, 1e-6);
    EXPECT_LT((back.vertex[v].rest - c.canonical.vertex[v].rest).norm(), 1e-5);
  }
  EXPECT_EQ(canonical_csv(back), csv);
  test::write_file(dir / "bad_canonical.csv", "bone,bone_name,part,t,angle,radial,cap,rest_x,rest_y,rest_z\n1,a,b,x\n");
  EXPECT_THROW(read_canonical_csv(dir / "bad_canonical.csv"), InputError);
}

}  // namespace
}  // namespace graft::synth
