// The matching of Biasotti et al. 2006 Sec. 3.2: its terms as written, its result checked
// against Boost's exact maximum common subgraph (McGregor 1982) on small graphs, and label
// transfer on meshes whose answer is known.
#include <gtest/gtest.h>

#include <boost/graph/adjacency_list.hpp>
#include <boost/graph/mcgregor_common_subgraphs.hpp>

#include <algorithm>
#include <cmath>
#include <random>
#include <string>

#include "core/mesh/io.hpp"
#include "core/structure/match.hpp"
#include "tests/support/structure_fixtures.hpp"
#include "tests/support/test_support.hpp"

namespace graft {
namespace {

using structure::NodePair;
using structure::ReebGraph;

// A hand-made graph: node k gets f_mean k / 10, area 1 / n and a descriptor from `desc`.
ReebGraph small_graph(int n, const std::vector<std::pair<int, int>>& arcs,
                      const std::vector<std::vector<double>>& desc) {
  ReebGraph g;
  g.nodes.resize(n);
  for (int k = 0; k < n; ++k) {
    g.nodes[k].f_mean = k / 10.0;
    g.nodes[k].area = 1.0 / n;
    g.nodes[k].descriptor = desc[k];
    g.nodes[k].faces = {k};
  }
  for (auto [a, b] : arcs) g.arcs.push_back({a, b, 1.0});
  g.face_node.resize(n);
  std::iota(g.face_node.begin(), g.face_node.end(), 0);
  return g;
}

using BoostDag = boost::adjacency_list<boost::vecS, boost::vecS, boost::bidirectionalS>;

BoostDag to_boost(const ReebGraph& g) {
  BoostDag d(g.nodes.size());
  for (const auto& a : g.arcs) boost::add_edge(a.from, a.to, d);
  return d;
}

// The size of a maximum common induced subgraph (connected or not), by Boost's exhaustive search.
int oracle_size(const ReebGraph& a, const ReebGraph& b) {
  const BoostDag da = to_boost(a), db = to_boost(b);
  int best = 0;
  boost::mcgregor_common_subgraphs_maximum_unique(da, db, false, [&](auto, auto, std::size_t size) {
    best = std::max(best, static_cast<int>(size));
    return true;
  });
  return best;
}

TEST(StructureMatch, BarredDifferenceAsWritten) {
  EXPECT_EQ(structure::relative_difference(0, 0), 0.0);
  EXPECT_DOUBLE_EQ(structure::relative_difference(2, 4), 0.5);
  EXPECT_DOUBLE_EQ(structure::relative_difference(4, 0), 1.0);
  structure::NodeStructure s1{1, 2, 5, 4, 4, 0.5}, s2{1, 1, 3, 2, 2, 0.25};
  // in 0, out 1/2, sub_n 2/5, sub_in 1/2, sub_out 1/2
  EXPECT_DOUBLE_EQ(structure::structural_term(s1, s2), (0 + 0.5 + 0.4 + 0.5 + 0.5) / 5);
  EXPECT_DOUBLE_EQ(structure::size_term(s1, s2), 0.5);
}

TEST(StructureMatch, NodeStructureCountsTheSubgraph) {
  // 0 -> 1, 0 -> 2, 2 -> 3, 1 -> 3 (a diamond) and 3 -> 4.
  const auto g = small_graph(5, {{0, 1}, {0, 2}, {1, 3}, {2, 3}, {3, 4}}, std::vector<std::vector<double>>(5, {1.0}));
  const auto s = structure::node_structure(g);
  EXPECT_EQ(s[0].sub_n, 5);
  EXPECT_EQ(s[0].out, 2);
  EXPECT_EQ(s[3].in, 2);
  EXPECT_EQ(s[1].sub_n, 3);  // 1, 3, 4
  EXPECT_EQ(s[1].sub_in, 1 + 2 + 1);
  EXPECT_EQ(s[1].sub_out, 1 + 1 + 0);
  EXPECT_DOUBLE_EQ(s[1].sub_s, 0.4);            // arcs 1->3 and 3->4, heads of area 0.2
  const auto r = structure::relevant_nodes(s);  // mean sub_n = (5 + 3 + 3 + 2 + 1) / 5
  EXPECT_EQ(std::vector<char>(r.begin(), r.end()), (std::vector<char>{1, 1, 1, 0, 0}));
}

TEST(StructureMatch, SubgraphOfALargerGraphIsFoundWhole) {
  // A: a root with three branches, one of them forked. B: A plus an extra limb and an extra tip.
  std::vector<std::vector<double>> da = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}, {1, 1, 0}, {0, 1, 1}, {1, 0, 1}};
  const auto a = small_graph(6, {{0, 1}, {0, 2}, {0, 3}, {3, 4}, {3, 5}}, da);
  auto db = da;
  db.push_back({0.3, 0.3, 0.3});
  db.push_back({0.9, 0.1, 0.4});
  const auto b = small_graph(8, {{0, 1}, {0, 2}, {0, 3}, {3, 4}, {3, 5}, {0, 6}, {1, 7}}, db);
  for (bool with_structure : {true, false}) {
    structure::MatchOptions o;
    o.structure = with_structure;
    o.induced = true;  // the oracle's definition
    const auto m = structure::match_graphs(a, b, o);
    EXPECT_TRUE(structure::is_common_subgraph(a, b, m.pairs));
    EXPECT_EQ(static_cast<int>(m.pairs.size()), oracle_size(a, b));
    EXPECT_EQ(m.pairs.size(), 6u);
    // Geometry alone finds the identity. With the structural terms, A's leaf 1 prefers B's
    // leaf 6 to B's node 1, which has a child: St_S and Sz_S at work, as the paper defines them.
    if (!with_structure) {
      for (const NodePair& p : m.pairs) EXPECT_EQ(p.source, p.target);
    }
  }
}

TEST(StructureMatch, RandomDagsStayCommonSubgraphsNearTheMaximum) {
  std::mt19937 rng(19);
  std::uniform_real_distribution<double> u(0, 1);
  double ratio = 0;
  const int trials = 25;
  for (int t = 0; t < trials; ++t) {
    auto random_dag = [&](int n) {
      std::vector<std::pair<int, int>> arcs;
      for (int v = 1; v < n; ++v) arcs.push_back({static_cast<int>(u(rng) * v), v});  // a tree down from 0
      if (u(rng) < 0.5) arcs.push_back({0, n - 1});
      std::sort(arcs.begin(), arcs.end());
      arcs.erase(std::unique(arcs.begin(), arcs.end()), arcs.end());
      std::vector<std::vector<double>> d(n);
      for (auto& x : d) x = {u(rng), u(rng), u(rng)};
      return small_graph(n, arcs, d);
    };
    const auto a = random_dag(6), b = random_dag(7);
    structure::MatchOptions o;
    o.induced = true;
    const auto m = structure::match_graphs(a, b, o);
    ASSERT_TRUE(structure::is_common_subgraph(a, b, m.pairs)) << t;
    const int best = oracle_size(a, b);
    ASSERT_LE(static_cast<int>(m.pairs.size()), best) << t;
    ratio += static_cast<double>(m.pairs.size()) / best;
  }
  // A heuristic: measured 0.84 of the maximum on these graphs.
  EXPECT_GE(ratio / trials, 0.75);
  std::cout << "mean size / maximum: " << ratio / trials << "\n";
}

TEST(StructureMatch, WithoutInducedArcsEveryNodeOfTheSmallerGraphIsTaken) {
  // The partial reading of "common subgraph": any one-to-one node map is one, whose arcs are
  // those both graphs have; the matching then goes on until a graph runs out of nodes.
  const auto a = small_graph(3, {{0, 1}, {0, 2}, {1, 2}}, {{1, 0}, {0, 1}, {1, 1}});
  const auto b = small_graph(3, {{0, 1}, {0, 2}}, {{1, 0}, {0, 1}, {1, 1}});
  structure::MatchOptions o;
  o.induced = false;
  EXPECT_EQ(structure::match_graphs(a, b, o).pairs.size(), 3u);
  o.induced = true;
  const auto m = structure::match_graphs(a, b, o);
  EXPECT_EQ(m.pairs.size(), 2u);  // the third would need B's missing arc 1 -> 2
  EXPECT_TRUE(structure::is_common_subgraph(a, b, m.pairs));
}

TEST(StructureMatch, MaxCostLeavesDissimilarNodesUnmatched) {
  const auto a = small_graph(3, {{0, 1}, {0, 2}}, {{1, 0}, {0, 1}, {1, 1}});
  const auto b = small_graph(3, {{0, 1}, {0, 2}}, {{1, 0}, {0, 1}, {-5, 9}});
  structure::MatchOptions o;
  o.max_cost = 0.3;
  const auto m = structure::match_graphs(a, b, o);
  EXPECT_EQ(m.pairs.size(), 2u);
  EXPECT_EQ(m.source_to_target[2], -1);
  // Extended, the left-out child of the root goes to the root's image's child that no node holds.
  ASSERT_EQ(m.reach.size(), 3u);
  EXPECT_EQ(m.reach[0], m.source_to_target[0]);
  EXPECT_EQ(m.reach[2], 2);
  o.extend = false;
  EXPECT_EQ(structure::match_graphs(a, b, o).reach[2], -1);
}

TEST(StructureMatch, AMeshMatchedToItselfTransfersItsOwnLabels) {
  auto [s, labels] = test::lopsided_creature(3, 4);
  Mesh m = Mesh::from_surface(s);
  m.set_labels(labels);
  for (auto f : {structure::Function::Centroid, structure::Function::Geodesic}) {
    SCOPED_TRACE(structure::to_string(f));
    structure::ReebOptions o;
    o.function = f;
    const auto g = structure::build_reeb_graph(m, o);
    const auto match = structure::match_graphs(g, g, {});
    // Every node is reached but roots that are not relevant (a small local minimum).
    EXPECT_GE(match.pairs.size(), g.nodes.size() * 9 / 10);
    for (const NodePair& p : match.pairs) EXPECT_EQ(p.source, p.target);
    // The nodes the matching left out are reached along the graph, each onto itself.
    for (std::size_t v = 0; v < g.nodes.size(); ++v) EXPECT_EQ(match.reach[v], static_cast<int>(v)) << v;
    const Labels out = structure::transfer_labels(g, g, m, match);
    EXPECT_GT(structure::labeled_area_share(m, out, labels), 0.95);
  }
}

TEST(StructureMatch, StarArmsMatchAcrossPoseAndScale) {
  // Two plus-shaped stars, the second bent, scaled and rotated: the centre matches the centre.
  const Surface a = test::plus_star();
  Surface b = test::capsule_star({Vec3(1.1, 0, 0), Vec3(-0.9, 0.2, 0), Vec3(0, 1.0, 0.3), Vec3(0.1, -1, 0)}, 0.25);
  const Eigen::Matrix3d rot = Eigen::AngleAxisd(1.1, Vec3(0.3, 1, 0.2).normalized()).toRotationMatrix();
  for (Vec3& p : b.vertices) p = 2.0 * (rot * p);
  structure::ReebOptions o;
  o.collapse_chains = true;
  const auto ga = structure::build_reeb_graph(Mesh::from_surface(a), o);
  const auto gb = structure::build_reeb_graph(Mesh::from_surface(b), o);
  ASSERT_EQ(ga.nodes.size(), 5u);
  ASSERT_EQ(gb.nodes.size(), 5u);
  const auto m = structure::match_graphs(ga, gb, {});
  EXPECT_EQ(m.pairs.size(), 5u);
  EXPECT_EQ(m.source_to_target[0], 0);
}

// Faces named by the arm (origin to tip) their centroid lies nearest, "body" within 0.45 of
// the centre: the labels of a star built from `tips`.
Labels star_arm_labels(const Surface& s, const std::vector<Vec3>& tips, const std::vector<std::string>& names) {
  Labels l;
  l.names = names;
  l.names.push_back("body");
  for (const auto& f : s.faces) {
    const Vec3 c = (s.vertices[f[0]] + s.vertices[f[1]] + s.vertices[f[2]]) / 3.0;
    int best = static_cast<int>(tips.size());
    double bd = 1e300;
    for (std::size_t k = 0; k < tips.size(); ++k) {
      const double t = std::clamp(c.dot(tips[k]) / tips[k].squaredNorm(), 0.0, 1.0);
      if (const double d = (c - t * tips[k]).norm(); d < bd) bd = d, best = static_cast<int>(k);
    }
    l.face.push_back(c.norm() < 0.45 ? static_cast<int>(tips.size()) : best);
  }
  return l;
}

// Four arms of one length at uneven angles in the z = 0 plane, and a short fifth out of it.
std::vector<Vec3> uneven_star_tips() {
  std::vector<Vec3> tips;
  for (double deg : {0.0, 75.0, 165.0, 250.0})
    tips.emplace_back(std::cos(deg * M_PI / 180), std::sin(deg * M_PI / 180), 0.0);
  tips.emplace_back(0.2, 0.1, 0.55);
  return tips;
}

TEST(StructureMatch, PlacementTellsAlikeArmsApartByWhereTheySit) {
  // Four arms of one length and radius at uneven angles in a plane, and a short one out of it: the
  // four look alike to the descriptors and to St_S, so only where they sit tells them apart (five
  // fingers around a palm). B is the star turned, scaled and built again (other faces, other node
  // order), and also mirrored (a left hand against a right one).
  const std::vector<Vec3> tips = uneven_star_tips();
  const std::vector<std::string> names = {"a", "b", "c", "d", "e"};
  const Surface sa = test::capsule_star(tips, 0.2, 0.07);
  Mesh a = Mesh::from_surface(sa);
  const Labels truth = star_arm_labels(sa, tips, names);
  const Eigen::Matrix3d rot = Eigen::AngleAxisd(2.0, Vec3(0.2, 0.4, 1).normalized()).toRotationMatrix();
  for (bool mirror : {false, true}) {
    SCOPED_TRACE(mirror ? "mirrored" : "turned");
    // B's arms listed in another order, so that its mesh and graph come out in another order too.
    std::vector<Vec3> tb;
    std::vector<std::string> nb;
    for (int k : {2, 0, 4, 3, 1}) {
      Vec3 t = rot * tips[k];
      if (mirror) t.x() = -t.x();
      tb.push_back(t), nb.push_back(names[k]);
    }
    const Surface sb = test::capsule_star(tb, 0.2, 0.07);
    Surface sb2 = sb;
    for (Vec3& p : sb2.vertices) p = 1.5 * p + Vec3(0.3, -2, 1);
    Mesh b = Mesh::from_surface(sb2);
    b.set_labels(star_arm_labels(sb, tb, nb));
    const auto ga = structure::build_reeb_graph(a), gb = structure::build_reeb_graph(b);
    structure::MatchOptions off;
    off.placement_weight = 0;
    // The borders kept where the patches end; each face its label through the default transfer
    // (the nearest face of its cheapest target node, where the matching is oriented). Through
    // the patches' majority labels alone, the area term swaps one pair of alike arms of the
    // turned star (0.874 of the area right).
    const structure::RefineOptions keep{0.0, 0, true, true};
    const auto placed =
        structure::match_graphs(ga, gb, {}, structure::node_placement(a, ga), structure::node_placement(b, gb));
    const auto blind =
        structure::match_graphs(ga, gb, off, structure::node_placement(a, ga), structure::node_placement(b, gb));
    const double with = structure::labeled_area_share(a, structure::transfer_labels(ga, a, gb, b, placed, keep), truth);
    const double without =
        structure::labeled_area_share(a, structure::transfer_labels(ga, a, gb, b, blind, keep), truth);
    std::printf("%s: %.3f of the area right with placements, %.3f without\n", mirror ? "mirrored" : "turned", with,
                without);
    EXPECT_GT(with, 0.9);
    EXPECT_GT(with, without);  // 0.79 and 0.64 without when written: the ties go by node order
  }
}

TEST(StructureMatch, NearestFacesKeepTwoLabelsOfOnePatchApart) {
  // The star above, its body labeled in two halves (z above and below 0): one body patch holds
  // both, so a patch-by-patch transfer gives all of it one half's name. B is the star turned,
  // scaled and rebuilt.
  const std::vector<Vec3> tips = uneven_star_tips();
  const std::vector<std::string> names = {"a", "b", "c", "d", "e"};
  auto halves = [](const Surface& s, Labels l, const Vec3& up) {
    l.names.push_back("under");
    const int body = static_cast<int>(l.names.size()) - 2, under = body + 1;
    for (std::size_t f = 0; f < s.faces.size(); ++f) {
      const auto& t = s.faces[f];
      const Vec3 c = (s.vertices[t[0]] + s.vertices[t[1]] + s.vertices[t[2]]) / 3.0;
      if (l.face[f] == body && c.dot(up) < 0) l.face[f] = under;
    }
    return l;
  };
  const Surface sa = test::capsule_star(tips, 0.2, 0.07);
  const Mesh a = Mesh::from_surface(sa);
  const Labels truth = halves(sa, star_arm_labels(sa, tips, names), Vec3::UnitZ());
  const Eigen::Matrix3d rot = Eigen::AngleAxisd(2.0, Vec3(0.2, 0.4, 1).normalized()).toRotationMatrix();
  std::vector<Vec3> tb;
  for (const Vec3& t : tips) tb.push_back(rot * t);
  const Surface sb = test::capsule_star(tb, 0.2, 0.07);
  Surface sb2 = sb;
  for (Vec3& p : sb2.vertices) p = 1.5 * p + Vec3(0.3, -2, 1);
  Mesh b = Mesh::from_surface(sb2);
  b.set_labels(halves(sb, star_arm_labels(sb, tb, names), rot * Vec3::UnitZ()));
  const auto ga = structure::build_reeb_graph(a), gb = structure::build_reeb_graph(b);
  const auto m =
      structure::match_graphs(ga, gb, {}, structure::node_placement(a, ga), structure::node_placement(b, gb));
  ASSERT_TRUE(m.oriented);
  const double nearest =
      structure::labeled_area_share(a, structure::transfer_labels(ga, a, gb, b, m, {0.0, 0, true, true}), truth);
  const double majority =
      structure::labeled_area_share(a, structure::transfer_labels(ga, a, gb, b, m, {0.0, 0, false, true}), truth);
  std::printf("nearest faces %.3f of the area right, majority per patch %.3f\n", nearest, majority);
  EXPECT_GT(nearest, 0.9);
  EXPECT_GT(nearest, majority + 0.05);
}

TEST(StructureMatch, NodePlacementIgnoresWhereAndHowLargeTheMeshIs) {
  const Surface s = test::capsule_star({Vec3(1, 0, 0), Vec3(-0.7, 0.6, 0), Vec3(0, -0.8, 0.4)}, 0.25);
  Surface moved = s;
  for (Vec3& p : moved.vertices) p = 3.0 * p + Vec3(5, -1, 2);
  const Mesh m = Mesh::from_surface(s), mm = Mesh::from_surface(moved);
  const auto g = structure::build_reeb_graph(m);
  const auto p = structure::node_placement(m, g), pm = structure::node_placement(mm, g);
  ASSERT_EQ(p.size(), g.nodes.size());
  Vec3 centre = Vec3::Zero();
  for (std::size_t k = 0; k < p.size(); ++k) {
    EXPECT_LT((p[k] - pm[k]).norm(), 1e-9) << k;
    centre += g.nodes[k].area * p[k];
  }
  EXPECT_LT(centre.norm(), 1e-9);  // centred on the area centroid
}

TEST(StructureMatch, LabeledAreaShareComparesNamesCaseInsensitively) {
  const Surface s = test::octahedron();
  const Mesh m = Mesh::from_surface(s);
  Labels truth, pred;
  truth.names = {"Head", "body"};
  pred.names = {"BODY", "head"};
  truth.face = {0, 0, 0, 0, 1, 1, 1, 1};
  pred.face = {1, 1, 1, 1, 0, 0, 1, 1};
  EXPECT_NEAR(structure::labeled_area_share(m, pred, truth), 0.75, 1e-12);
}

}  // namespace
}  // namespace graft
