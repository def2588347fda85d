// The session's structural part without a window: the open mesh's graph built on a worker and
// following the mesh, "label from this mesh" as an undoable history entry, and a result that
// arrives after the mesh changed dropped with a message.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "app/gui/session.hpp"
#include "core/mesh/io.hpp"
#include "core/structure/match.hpp"
#include "core/util/error.hpp"

namespace graft {
namespace {

namespace fs = std::filesystem;

// A dab at the vertex nearest the mean of the vertices (the body: its Reeb node is the root,
// which every match takes; a head tip's node may stay unmatched), `fraction` of the diagonal wide.
void structure_session_paint_body(gui::Session& s, double fraction) {
  const TriMesh& tri = s.mesh().tri();
  Vec3 mean = Vec3::Zero();
  auto at = [&](int v) {
    const auto& p = tri.point(TriMesh::VertexHandle(v));
    return Vec3(p[0], p[1], p[2]);
  };
  for (int v = 0; v < s.mesh().num_vertices(); ++v) mean += at(v);
  mean /= double(s.mesh().num_vertices());
  int best = 0;
  for (int v = 0; v < s.mesh().num_vertices(); ++v)
    if ((at(v) - mean).norm() < (at(best) - mean).norm()) best = v;
  int face = -1;
  for (auto fh : tri.vf_range(TriMesh::VertexHandle(best))) face = fh.idx();
  s.paint({face, Vec3(1.0 / 3, 1.0 / 3, 1.0 / 3)}, fraction * s.diagonal(), false);
}

TEST(GuiStructureSession, TheGraphFollowsTheMeshAndLabelsComeFromThePickedMesh) {
  const fs::path db = GRAFT_DEFAULT_DB;
  if (!fs::exists(db / "biped" / "biped_00_lo.off")) GTEST_SKIP() << "no default database";
  gui::Session s;
  EXPECT_EQ(s.mesh_graph(), nullptr);  // no mesh
  semantic::DatabaseOptions options;
  options.method = geodesic::Method::Heat;
  s.database().start(db, options);
  s.database().wait();
  s.open(db / "biped" / "biped_00_lo.off");
  EXPECT_THROW(s.start_label_from(), InputError);  // nothing picked
  s.wait_mesh_graph();
  const auto graph = s.mesh_graph();
  ASSERT_NE(graph, nullptr) << s.mesh_graph_error();
  EXPECT_EQ(static_cast<int>(graph->face_node.size()), s.mesh().num_faces());
  EXPECT_EQ(s.mesh_graph(), graph) << "built once per mesh state";

  structure_session_paint_body(s, 0.1);
  s.structural = true;
  s.start_query();
  s.wait_query();
  ASSERT_TRUE(s.results());
  ASSERT_TRUE(s.results()->error.empty()) << s.results()->error;
  ASSERT_FALSE(s.results()->hits.empty());
  // The user picks another biped's answer: its labels are the ones to carry over.
  const auto& hits = s.results()->hits;
  const auto biped = std::find_if(hits.begin(), hits.end(), [](const auto& h) { return h.name == "biped_01_lo"; });
  ASSERT_NE(biped, hits.end());
  s.pick_result(static_cast<int>(biped - hits.begin()));
  const auto& hit = *biped;
  EXPECT_FALSE(hit.nodes.empty()) << "a structural hit names its node pairs";
  for (const auto& [painted, matched] : hit.nodes) {
    EXPECT_LT(painted, static_cast<int>(graph->nodes.size()));
    const auto target = s.entry_graph(hit.entry);
    ASSERT_NE(target, nullptr);
    EXPECT_LT(matched, static_cast<int>(target->nodes.size()));
  }
  // A paint keeps the mesh, so the graph stays the one built.
  EXPECT_EQ(s.mesh_graph(), graph);
  const std::size_t before = s.history().entries().size();
  s.start_label_from();
  EXPECT_THROW(s.start_label_from(), InputError);  // one at a time
  s.wait_label_from();
  ASSERT_TRUE(s.label_from_error().empty()) << s.label_from_error();
  ASSERT_EQ(s.history().entries().size(), before + 1);
  EXPECT_EQ(s.history().current().action, "label");
  ASSERT_TRUE(s.mesh().has_labels());
  const Mesh truth = load_mesh(db / "biped" / "biped_00_lo.off");
  EXPECT_GT(structure::labeled_area_share(truth, s.mesh().labels(), truth.labels()), 0.5);
  // The labeled mesh is a new state: its graph is built for it (the same faces, the same graph).
  s.wait_mesh_graph();
  ASSERT_NE(s.mesh_graph(), nullptr);
  EXPECT_EQ(s.mesh_graph()->face_node, graph->face_node);
  ASSERT_TRUE(s.undo());
  EXPECT_EQ(s.history().current().action, "paint");

  // Paint while the labels are on their way: they belong to the old state, and are dropped.
  s.start_label_from();
  structure_session_paint_body(s, 0.2);
  const std::size_t painted = s.history().entries().size();
  s.wait_label_from();
  EXPECT_NE(s.label_from_error().find("changed"), std::string::npos) << s.label_from_error();
  EXPECT_EQ(s.history().entries().size(), painted);
  EXPECT_EQ(s.history().current().action, "paint");
}

// A dab on a biped's fingertips: the hits come ranked by their matching's cost, and the first four
// are the other bipeds' hands (4 of 4 when written; ranked by their share of their meshes alone, a
// quadruped's leg came third).
TEST(GuiStructureSession, StructuralHitsAreRankedByTheirMatchingCost) {
  const fs::path db = GRAFT_DEFAULT_DB;
  if (!fs::exists(db / "biped" / "biped_00_lo.off")) GTEST_SKIP() << "no default database";
  gui::Session s;
  semantic::DatabaseOptions options;
  options.method = geodesic::Method::Heat;
  s.database().start(db, options);
  s.database().wait();
  s.open(db / "biped" / "biped_00_lo.off");
  const Mesh& m = s.mesh();
  const Labels& l = m.labels();
  const int hand = static_cast<int>(std::find(l.names.begin(), l.names.end(), "hand") - l.names.begin());
  ASSERT_LT(hand, static_cast<int>(l.names.size()));
  // The hand's face farthest from the mesh's centre: the fingertips, away from the wrist.
  const TriMesh& tri = m.tri();
  auto centre_of = [&](TriMesh::FaceHandle fh) {
    Vec3 c = Vec3::Zero();
    for (auto vh : tri.fv_range(fh)) c += Vec3(tri.point(vh)[0], tri.point(vh)[1], tri.point(vh)[2]) / 3.0;
    return c;
  };
  Vec3 mean = Vec3::Zero();
  for (auto fh : tri.faces()) mean += centre_of(fh) / double(m.num_faces());
  int face = -1;
  double far = -1;
  for (auto fh : tri.faces())
    if (l.face[static_cast<std::size_t>(fh.idx())] == hand && (centre_of(fh) - mean).norm() > far)
      far = (centre_of(fh) - mean).norm(), face = fh.idx();
  s.paint({face, Vec3(1.0 / 3, 1.0 / 3, 1.0 / 3)}, 0.04 * s.diagonal(), false);
  s.structural = true;
  s.start_query();
  s.wait_query();
  ASSERT_TRUE(s.results());
  ASSERT_TRUE(s.results()->error.empty()) << s.results()->error;
  const auto& hits = s.results()->hits;
  ASSERT_GE(hits.size(), 4u);
  for (std::size_t k = 1; k < hits.size(); ++k) EXPECT_LE(hits[k - 1].cost, hits[k].cost) << k;
  const auto& entries = s.database().snapshot()->db.entries();
  // The label holding most of a hit's faces (those with all three vertices in it).
  auto mostly = [&](const gui::QueryOutcome::Hit& h) {
    const Mesh& t = *entries[static_cast<std::size_t>(h.entry)].mesh;
    std::vector<int> votes(t.labels().names.size(), 0);
    const TriMesh& tt = t.tri();
    std::vector<char> on(static_cast<std::size_t>(t.num_vertices()), 0);
    for (int v : h.vertices) on[static_cast<std::size_t>(v)] = 1;
    for (auto fh : tt.faces()) {
      bool all = true;
      for (auto vh : tt.fv_range(fh)) all = all && on[static_cast<std::size_t>(vh.idx())];
      const int lab = t.labels().face[static_cast<std::size_t>(fh.idx())];
      if (all && lab >= 0) ++votes[static_cast<std::size_t>(lab)];
    }
    return t.labels().names[static_cast<std::size_t>(std::max_element(votes.begin(), votes.end()) - votes.begin())];
  };
  // The same hits ranked by their share's closeness to the painted share alone.
  auto by_share = hits;
  const double share = s.results()->share;
  std::stable_sort(by_share.begin(), by_share.end(), [share](const auto& a, const auto& b) {
    return std::abs(std::log(a.share / share)) < std::abs(std::log(b.share / share));
  });
  int hands = 0, hands_by_share = 0;
  for (std::size_t k = 0; k < 4; ++k) {
    std::printf("hit %zu: %s, d %.3f, mostly %s; by share: %s, mostly %s\n", k + 1, hits[k].name.c_str(), hits[k].cost,
                mostly(hits[k]).c_str(), by_share[k].name.c_str(), mostly(by_share[k]).c_str());
    hands += mostly(hits[k]) == "hand";
    hands_by_share += mostly(by_share[k]) == "hand";
  }
  EXPECT_GE(hands, 3);
  EXPECT_GT(hands, hands_by_share);
}

}  // namespace
}  // namespace graft
