// Transfer on generated creatures (core/synth): the same creature at two resolutions with a known
// rigid motion between them, and a swap between two different creatures.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <string>

#include "core/select/query.hpp"
#include "core/semantic/database.hpp"
#include "core/synth/creature.hpp"
#include "core/transfer/swap.hpp"
#include "tests/support/test_support.hpp"

namespace graft::transfer {
namespace {

Mesh to_mesh(const synth::Creature& c, const Eigen::Matrix3d& r = Eigen::Matrix3d::Identity(),
             const Vec3& t = Vec3::Zero()) {
  Surface s = c.surface;
  for (auto& p : s.vertices) p = r * p + t;
  Mesh m = Mesh::from_surface(s, "creature");
  m.set_labels(Labels{c.label_names, c.face_label});
  return m;
}

using test::index_pair;

TEST(TransferSynth, SemanticAlignmentAcrossResolutionsIsNotWorseThanGeometric) {
  synth::Rng rng(7);
  const auto params = synth::random_valid_params("biped", rng);
  const auto levels = synth::make_creature_resolutions(params, {1500, 4000});
  ASSERT_EQ(levels.size(), 2u);
  const Eigen::Matrix3d rot = Eigen::AngleAxisd(0.8, Vec3(0.3, 1.0, 0.2).normalized()).toRotationMatrix();
  const Vec3 shift(0.5, 0.2, -0.3);
  const Mesh input = to_mesh(levels[0]);
  const Mesh target = to_mesh(levels[1], rot, shift);
  auto p = index_pair(input, target);
  const Features fi = compute_features(input, p->index->descriptor(0));
  const Features ft = compute_features(target, p->index->descriptor(1));
  for (const char* label : {"head", "hand"}) {
    const Cut cut = cut_selection(input, input.label_vertices(input.labels().find(label)));
    const auto patches =
        extract_patches(target, grow_region(target, target.label_vertices(target.labels().find(label)), 0.3));
    const auto pairing = pair_patches(cut, patches, fi, ft);
    // Variants: the rim ICP of Sec. 6.1 with Eq. 8's semantic weights, the same with geometric
    // weights only, and Graft's default (the whole-region fit, then the bounded rim ICP).
    double err[3][2] = {{0, 0}, {0, 0}, {0, 0}};
    for (int variant = 0; variant < 3; ++variant) {
      AlignOptions o;
      o.whole_region = variant == 2;
      if (variant == 1) {
        o.weights = MatchWeights::geometric();
        o.ring = 0;
      }
      for (int h = 0; h < static_cast<int>(cut.holes.size()); ++h) {
        const Alignment al = align_patch(fi, cut, h, ft, patches[pairing[h]], o);
        const Vec3 c = cut.holes[h].centroid;
        err[variant][0] = std::max(err[variant][0], Eigen::AngleAxisd(al.transform.rotation * rot).angle());
        err[variant][1] = std::max(err[variant][1], (al.transform.apply(rot * c + shift) - c).norm());
      }
    }
    std::printf(
        "[creature %s, 1.5k -> 4k vertices] rotation error: rim semantic %.4f rad, rim geometric %.4f rad, "
        "whole region %.4f rad; translation error: %.4f, %.4f, %.4f\n",
        label, err[0][0], err[1][0], err[2][0], err[0][1], err[1][1], err[2][1]);
    EXPECT_LE(err[0][0], err[1][0] + 0.02) << label;
    EXPECT_LE(err[0][1], err[1][1] + 0.005) << label;
    // The rim alone leaves the hands' roll free (nearly circular wrists, mirrored descriptors);
    // the whole region's shape fixes it, so the default must do at least as well as the rim,
    // and both within bounds that keep it from getting worse unnoticed.
    EXPECT_LE(err[2][0], err[0][0] + 0.02) << label;
    const bool head = std::string(label) == "head";
    EXPECT_LT(err[0][0], head ? 0.3 : 0.5) << label;
    EXPECT_LT(err[0][1], head ? 0.015 : 0.05) << label;
    EXPECT_LT(err[2][0], 0.25) << label;
    EXPECT_LT(err[2][1], 0.02) << label;
  }
}

TEST(TransferSynth, HeadSwapBetweenTwoCreaturesIsOneCleanSurface) {
  synth::Rng rng(11);
  const auto a = synth::make_creature(synth::random_valid_params("biped", rng));
  const auto b = synth::make_creature(synth::random_valid_params("biped", rng), {3000});
  const Mesh input = to_mesh(a), target = to_mesh(b);
  auto p = index_pair(input, target);
  const auto r = swap_region(input, p->index->descriptor(0), input.label_vertices(input.labels().find("head")), target,
                             p->index->descriptor(1), target.label_vertices(target.labels().find("head")));
  const SurfaceCheck c = check_surface(r.mesh);
  std::printf("[creature head swap] %d vertices, max gap %.4g, self-intersections %d\n", r.mesh.num_vertices(),
              r.report.max_gap, c.self_intersections);
  EXPECT_EQ(c.components, 1);
  EXPECT_EQ(c.boundary_loops, 0);
  EXPECT_TRUE(c.manifold);
  EXPECT_EQ(c.self_intersections, 0);
  EXPECT_LT(r.report.max_gap, 0.05);
}

}  // namespace
}  // namespace graft::transfer
