// The new part takes the removed part's place: its direction (rim centre to part centroid)
// within METHOD §5's 40 degrees of the removed part's, on the failure shapes the rim alone
// (Sec. 6.1 of Chaudhuri et al.'s semantic swap) gets wrong on real meshes.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "core/mesh/io.hpp"
#include "core/mesh/topology.hpp"
#include "core/select/query.hpp"
#include "core/transfer/swap.hpp"
#include "core/util/error.hpp"
#include "tests/support/test_support.hpp"

namespace graft::transfer {
namespace {

struct Shape {
  const char* name;
  const char* input;
  const char* target;
  const char* label;
  int holes;
};

double worst_direction(const SwapResult& r) {
  double worst = 0.0;
  for (const auto& s : r.report.seams) worst = std::max(worst, s.direction_deg);
  return worst;
}

// The part's vertices painted, the donor found by the query (as `graft swap` finds it).
SwapResult swap_label(const Mesh& input, const Mesh& target, const test::IndexedPair& p, const char* label,
                      bool whole_region) {
  SwapOptions o;
  o.align.whole_region = whole_region;
  const std::vector<int> selection = input.label_vertices(input.labels().find(label));
  const std::vector<int> region = select::donor_region(*p.index, 0, selection, 1);
  return swap_region(input, p.da(), selection, target, p.db_(), region, o);
}

// Four legs that the rim alone points along the belly, a tail it turns back over the rump, feet
// it points along the shin, a hand it folds over the wrist (40 degrees and more): each case is
// measured with the rim alone too, so the test shows what it guards against.
TEST(TransferDirection, NewPartsPointWhereTheRemovedOnesDid) {
  const auto psb = test::psb_dir();
  if (psb.empty()) GTEST_SKIP() << "no PSB data";
  const Shape shapes[] = {
      {"four legs", "FourLeg/381.off", "FourLeg/383.off", "leg", 4},
      {"tail", "FourLeg/383.off", "FourLeg/385.off", "tail", 1},
      {"feet", "Human/1.off", "Human/11.off", "foot", 2},
      {"hands", "Human/1.off", "Human/11.off", "hand", 2},
  };
  for (const auto& c : shapes) {
    const Mesh input = load_mesh(psb / c.input);
    const Mesh target = load_mesh(psb / c.target);
    const auto p = test::index_pair(input, target);
    const SwapResult rim = swap_label(input, target, *p, c.label, false);
    const SwapResult whole = swap_label(input, target, *p, c.label, true);
    std::printf("[%s] worst direction error: rim alone %.1f deg, whole region %.1f deg (align %.1f ms, fuse %.1f ms)\n",
                c.name, worst_direction(rim), worst_direction(whole), whole.report.align_ms, whole.report.fuse_ms);
    ASSERT_EQ(whole.report.components, c.holes) << c.name;
    EXPECT_GT(worst_direction(rim), 40.0) << c.name << ": the rim alone no longer fails here; pick a harder case";
    EXPECT_LE(worst_direction(whole), 40.0) << c.name;
    // Each hole got its own patch.
    std::vector<int> used = whole.report.patch_of_hole;
    std::sort(used.begin(), used.end());
    EXPECT_EQ(std::unique(used.begin(), used.end()), used.end()) << c.name;
    const SurfaceCheck check = check_surface(whole.mesh);
    EXPECT_EQ(check.components, 1) << c.name;
    EXPECT_EQ(check.boundary_loops, 0) << c.name;
    EXPECT_TRUE(check.manifold) << c.name;
  }
}

// A leg whose removed part stands only 0.43 rim radii off its rim (a short thick leg cut high):
// below the depth at which the whole-region fit alone is trusted, the rim alone turned the new leg
// 51 degrees off. Both fits are made there now and the one pointing where the removed leg did is
// kept; with that comparison switched off the case still fails, so the test shows what it guards.
TEST(TransferDirection, AShallowLegIsAlignedBothWaysAndKeepsTheRightOne) {
  const auto psb = test::psb_dir();
  if (psb.empty()) GTEST_SKIP() << "no PSB data";
  const Mesh input = load_mesh(psb / "FourLeg/383.off");
  const Mesh target = load_mesh(psb / "FourLeg/385.off");
  const auto p = test::index_pair(input, target);
  const std::vector<int> selection = input.label_vertices(input.labels().find("leg"));
  const std::vector<int> region = select::donor_region(*p->index, 0, selection, 1);
  SwapOptions o;
  const SwapResult both = swap_region(input, p->da(), selection, target, p->db_(), region, o);
  o.align.min_compared_depth = o.align.min_region_depth;  // the rim alone below the region's depth
  const SwapResult single = swap_region(input, p->da(), selection, target, p->db_(), region, o);
  std::printf("worst leg direction: compared %.1f deg, rim alone when shallow %.1f deg\n", worst_direction(both),
              worst_direction(single));
  ASSERT_EQ(both.report.components, 4);
  EXPECT_GT(worst_direction(single), 40.0) << "the shallow leg no longer fails without the comparison";
  EXPECT_LE(worst_direction(both), 40.0);
  const SurfaceCheck check = check_surface(both.mesh);
  EXPECT_EQ(check.components, 1);
  EXPECT_EQ(check.boundary_loops, 0);
  EXPECT_TRUE(check.manifold);
}

// Where the rim ICP turns a part further than its bound from the whole-region fit, the clamped
// fit keeps the ring's centre where the rim put it; that shift alone turned FourLeg/381's second
// ear (the pig's ear where the cow has ear and horn) 24 degrees further off the region's direction
// in the benchmark (49 degrees off the removed part's). Such a part is turned back about that
// centre to the rim ICP's bound now: every part of the swap points within it of the region's
// direction, which the clamped fit alone does not (so the test shows what it guards), and the
// new parts point no further from the removed ones than the clamped fit's.
TEST(TransferDirection, AClampedRimFitKeepsTheRegionsDirection) {
  const auto psb = test::psb_dir();
  if (psb.empty()) GTEST_SKIP() << "no PSB data";
  const Mesh input = load_mesh(psb / "FourLeg/381.off");
  const Mesh target = load_mesh(psb / "FourLeg/383.off");
  const auto p = test::index_pair(input, target);
  const std::vector<int> selection = input.label_vertices(input.labels().find("earhorn"));
  const std::vector<int> region = select::donor_region(*p->index, 0, selection, 1);
  SwapOptions o;
  const SwapResult turned = swap_region(input, p->da(), selection, target, p->db_(), region, o);
  o.align.keep_region_direction = false;
  const SwapResult clamped = swap_region(input, p->da(), selection, target, p->db_(), region, o);
  auto worst_turn = [](const SwapResult& r) {
    double worst = 0.0;
    for (const Alignment& a : r.report.alignments) worst = std::max(worst, a.turn_deg);
    return worst;
  };
  std::printf(
      "[earhorn] worst direction: turned back %.1f deg, clamped only %.1f deg; off the region's: %.2f, %.2f deg\n",
      worst_direction(turned), worst_direction(clamped), worst_turn(turned), worst_turn(clamped));
  ASSERT_EQ(turned.report.components, 2);
  EXPECT_GT(worst_turn(clamped), o.align.max_turn_deg + 2.0) << "the clamped fit no longer turns the part here";
  EXPECT_LE(worst_turn(turned), o.align.max_turn_deg + 1.0);
  EXPECT_LE(worst_direction(turned), worst_direction(clamped));
  EXPECT_LE(worst_direction(turned), 40.0);
  EXPECT_EQ(turned.report.made_self_intersections(), 0);
  const SurfaceCheck check = check_surface(turned.mesh);
  EXPECT_EQ(check.components, 1);
  EXPECT_EQ(check.boundary_loops, 0);
  EXPECT_TRUE(check.manifold);
}

// The measure itself: a swap of a part for a copy of itself is in place (a few degrees at most,
// from the seam's re-fit), and the user's tilt turns the new part by about as much.
TEST(TransferDirection, TiltAroundTheRimTurnsTheNewPartByItsAngle) {
  const auto psb = test::psb_dir();
  if (psb.empty()) GTEST_SKIP() << "no PSB data";
  const Mesh input = load_mesh(psb / "Human/1.off");
  const auto p = test::index_pair(input, input);
  const std::vector<int> head = input.label_vertices(input.labels().find("head"));
  SwapOptions o;
  const SwapResult same = swap_region(input, p->da(), head, input, p->db_(), head, o);
  o.adjust.tilt_deg = 30.0;
  const SwapResult tilted = swap_region(input, p->da(), head, input, p->db_(), head, o);
  o.adjust = {};
  o.adjust.twist_deg = 90.0;
  o.adjust.scale = 1.2;
  const SwapResult twisted = swap_region(input, p->da(), head, input, p->db_(), head, o);
  std::printf(
      "[head onto itself] direction %.1f deg; tilted 30: %.1f deg; twisted 90 and scaled 1.2: %.1f deg, scale "
      "%.3f\n",
      worst_direction(same), worst_direction(tilted), worst_direction(twisted),
      twisted.report.alignments[0].transform.scale);
  EXPECT_LT(worst_direction(same), 5.0);
  EXPECT_NEAR(worst_direction(tilted), 30.0, 8.0);
  EXPECT_NEAR(twisted.report.alignments[0].transform.scale / same.report.alignments[0].transform.scale, 1.2, 1e-9);
}

// No patch fills two holes: two painted hands and a one-hand region is a clear error.
TEST(TransferDirection, FewerPiecesThanHolesIsAClearError) {
  const auto psb = test::psb_dir();
  if (psb.empty()) GTEST_SKIP() << "no PSB data";
  const Mesh input = load_mesh(psb / "Human/1.off");
  const Mesh target = load_mesh(psb / "Human/11.off");
  const auto p = test::index_pair(input, target);
  const std::vector<int> hands = input.label_vertices(input.labels().find("hand"));
  const auto target_hands = connected_regions(target, target.label_vertices(target.labels().find("hand")));
  ASSERT_EQ(target_hands.size(), 2u);
  try {
    swap_region(input, p->da(), hands, target, p->db_(), target_hands[0]);
    FAIL() << "a one-piece region filled two holes";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("1 usable piece(s) for 2 hole(s)"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace graft::transfer
