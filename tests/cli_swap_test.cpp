#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <set>

#include "core/mesh/io.hpp"
#include "core/mesh/topology.hpp"
#include "tests/support/test_support.hpp"

namespace graft {
namespace {

namespace fs = std::filesystem;

// A labeled sphere ("head" cap, "body" below) written as OFF + PSB labels.
// `domed`: the head drawn out above z = 0.6 into a dome with its apex at z = 1.6 (the rim, at
// z = 0.5, unchanged), a part told from the plain head by its shape.
fs::path write_labeled_sphere(const fs::path& dir, const std::string& stem, bool open = false, bool domed = false) {
  Surface s = test::icosphere(3);
  if (domed)
    for (auto& p : s.vertices)
      if (p.z() > 0.6) p.z() = 0.6 + 2.5 * (p.z() - 0.6);
  Mesh m = Mesh::from_surface(s, stem);
  Labels l;
  l.names = {"head", "body"};
  for (const Tri& t : s.faces) {
    l.face.push_back((s.vertices[t[0]].z() + s.vertices[t[1]].z() + s.vertices[t[2]].z()) / 3 > 0.5 ? 0 : 1);
  }
  if (open) {  // without its lowest faces: an open border at the bottom
    Surface cut;
    cut.vertices = s.vertices;
    Labels kept{l.names, {}};
    for (std::size_t f = 0; f < s.faces.size(); ++f) {
      const Tri& t = s.faces[f];
      if ((s.vertices[t[0]].z() + s.vertices[t[1]].z() + s.vertices[t[2]].z()) / 3 < -0.9) continue;
      cut.faces.push_back(t);
      kept.face.push_back(l.face[f]);
    }
    m = Mesh::from_surface(cut, stem);
    l = kept;
  }
  m.set_labels(l);
  const fs::path path = dir / (stem + ".off");
  save_mesh(m, path);
  save_psb_labels(l, psb_labels_path(path));
  return path;
}

std::string selection_file(const fs::path& dir, const std::string& name, const std::vector<int>& v) {
  save_selection(v, dir / name);
  return (dir / name).string();
}

TEST(CliSwap, HumanHeadThroughTheExecutableWritesMeshLabelsAndJson) {
  const auto psb = test::psb_dir();
  if (psb.empty()) GTEST_SKIP() << "no PSB data";
  const fs::path dir = test::temp_dir("cli_swap_human");
  const Mesh input = load_mesh(psb / "Human/9.off");
  const std::string sel = selection_file(dir, "head.txt", input.label_vertices(input.labels().find("head")));
  const fs::path out = dir / "swapped.off", json = dir / "swap.json";
  const auto r = test::run_graft("swap --mesh " + (psb / "Human/9.off").string() + " --selection " + sel +
                                 " --target " + (psb / "Human/1.off").string() + " --method heat --cache-dir " +
                                 (dir / "cache").string() + " --out " + out.string() + " --json " + json.string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(test::read_file(json));
  for (const char* key : {"out", "vertices", "faces", "components", "boundary_loops", "manifold", "self_intersections",
                          "seam", "timings_ms"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  for (const char* key : {"max_gap", "rings"}) EXPECT_TRUE(j["seam"].contains(key)) << key;
  for (const char* key : {"fit", "query", "align", "fuse"}) EXPECT_TRUE(j["timings_ms"].contains(key)) << key;
  EXPECT_EQ(j["out"], out.string());
  EXPECT_EQ(j["components"], 1);
  EXPECT_EQ(j["boundary_loops"], 0);
  EXPECT_EQ(j["manifold"], true);
  EXPECT_EQ(j["self_intersections"], 0);
  EXPECT_LT(j["seam"]["max_gap"].get<double>(), 0.05 * bounding_diagonal(input));
  // The written mesh and its labels load back, every face labeled, a head among the labels.
  const Mesh back = load_mesh(out, {true, std::nullopt, true});
  EXPECT_EQ(back.num_vertices(), j["vertices"].get<int>());
  EXPECT_GE(back.labels().find("head"), 0);
  // The removed head is gone: of its vertices more than 3 edges inside its rim (outside the seam
  // band the re-meshing may keep), none is in the written mesh.
  const Surface in_s = input.to_surface(), out_s = back.to_surface();
  const std::vector<int> head = input.label_vertices(input.labels().find("head"));
  std::vector<char> selected(input.num_vertices(), 0);
  for (int v : head) selected[v] = 1;
  std::vector<int> depth(input.num_vertices(), -1), frontier;
  for (int v = 0; v < input.num_vertices(); ++v)
    if (!selected[v]) depth[v] = 0, frontier.push_back(v);
  const TriMesh& tri = input.tri();
  for (int d = 1; !frontier.empty(); ++d) {
    std::vector<int> next;
    for (int v : frontier)
      for (auto w : tri.vv_range(TriMesh::VertexHandle(v)))
        if (depth[w.idx()] < 0) depth[w.idx()] = d, next.push_back(w.idx());
    frontier = std::move(next);
  }
  std::set<std::array<double, 3>> written;
  for (const Vec3& p : out_s.vertices) written.insert({p.x(), p.y(), p.z()});
  int deep = 0, kept = 0;
  for (int v : head) {
    if (depth[v] <= 3) continue;
    ++deep;
    const Vec3& p = in_s.vertices[v];
    kept += written.count({p.x(), p.y(), p.z()}) ? 1 : 0;
  }
  std::printf("Human/9 head: %d of its %zu vertices deep inside, %d of them in the result\n", deep, head.size(), kept);
  EXPECT_GT(deep, 100);
  EXPECT_EQ(kept, 0);
}

// The user's correction through the executable: --twist, --tilt and --scale are recorded in the
// JSON and move the new part (a 30-degree tilt turns its direction by about as much); the
// per-hole direction error and how the part was aligned are reported; bad values are refused.
TEST(CliSwap, TwistTiltAndScaleAreAppliedAndRecorded) {
  const auto psb = test::psb_dir();
  if (psb.empty()) GTEST_SKIP() << "no PSB data";
  const fs::path dir = test::temp_dir("cli_swap_adjust");
  const Mesh input = load_mesh(psb / "Human/9.off");
  const std::string sel = selection_file(dir, "head.txt", input.label_vertices(input.labels().find("head")));
  auto run = [&](const std::string& extra, const std::string& stem) {
    return test::run_graft("swap --mesh " + (psb / "Human/9.off").string() + " --selection " + sel + " --target " +
                           (psb / "Human/1.off").string() + " --method heat --cache-dir " + (dir / "cache").string() +
                           " --out " + (dir / (stem + ".off")).string() + " --json " +
                           (dir / (stem + ".json")).string() + " " + extra);
  };
  ASSERT_EQ(run("", "plain").exit_code, 0);
  const auto r = run("--twist 45 --tilt 30 --scale 1.1", "adjusted");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto plain = nlohmann::json::parse(test::read_file(dir / "plain.json"));
  const auto j = nlohmann::json::parse(test::read_file(dir / "adjusted.json"));
  EXPECT_EQ(j["adjustment"]["twist_deg"], 45.0);
  EXPECT_EQ(j["adjustment"]["tilt_deg"], 30.0);
  EXPECT_EQ(j["adjustment"]["scale"], 1.1);
  EXPECT_EQ(plain["adjustment"]["scale"], 1.0);
  const auto& hole = j["seam"]["per_hole"][0];
  const auto& plain_hole = plain["seam"]["per_hole"][0];
  EXPECT_TRUE(plain_hole["from_region"].get<bool>());
  EXPECT_LE(plain_hole["direction_deg"].get<double>(), 40.0);
  EXPECT_NEAR(hole["direction_deg"].get<double>(), 30.0, 10.0);
  EXPECT_NEAR(hole["scale"].get<double>() / plain_hole["scale"].get<double>(), 1.1, 1e-6);
  EXPECT_EQ(j["max_direction_deg"], hole["direction_deg"]);
  for (const char* bad : {"--scale 0", "--scale -1", "--twist nan"}) {
    const auto b = run(bad, "bad");
    EXPECT_NE(b.exit_code, 0) << bad;
    EXPECT_NE(b.err.find("error:"), std::string::npos) << bad << ": " << b.err;
    EXPECT_FALSE(fs::exists(dir / "bad.off")) << bad;
  }
}

// The donor's part arrives through the executable: a plain sphere's head swapped for a domed
// one, the result's top is the dome's apex (0.6 above the plain top, which is gone), and its
// head is the dome's shape.
TEST(CliSwap, TheDonorsDomeReplacesThePlainHead) {
  const fs::path dir = test::temp_dir("cli_swap_dome");
  const fs::path a = write_labeled_sphere(dir, "plain"), b = write_labeled_sphere(dir, "domed", false, true);
  const Mesh ma = load_mesh(a), mb = load_mesh(b);
  const fs::path out = dir / "out.off";
  const auto r = test::run_graft("swap --mesh " + a.string() + " --selection " +
                                 selection_file(dir, "head.txt", ma.label_vertices(ma.labels().find("head"))) +
                                 " --target " + b.string() + " --region " +
                                 selection_file(dir, "dome.txt", mb.label_vertices(mb.labels().find("head"))) +
                                 " --method heat --cache-dir " + (dir / "cache").string() + " --out " + out.string() +
                                 " --json " + (dir / "swap.json").string());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Mesh back = load_mesh(out, {true, std::nullopt, true});
  const Surface s = back.to_surface();
  double top = -1e9, near_old_top = 1e9;
  for (const Vec3& p : s.vertices) {
    top = std::max(top, p.z());
    near_old_top = std::min(near_old_top, (p - Vec3(0, 0, 1)).norm());
  }
  // Every result vertex above the plain head's top (z = 1) lies on the dome: undone, the dome's
  // stretch puts it back on the unit sphere (a turn of the dome about its axis, which the rim
  // alone leaves free, keeps it there).
  double worst = 0;
  int high = 0;
  for (const Vec3& p : s.vertices) {
    if (p.z() <= 1.0) continue;
    ++high;
    const Vec3 unstretched(p.x(), p.y(), 0.6 + (p.z() - 0.6) / 2.5);
    worst = std::max(worst, std::abs(unstretched.norm() - 1.0));
  }
  std::printf("dome swap: top %.3f, nearest to the old top %.3f, %d vertices above z = 1, worst %.4f off the dome\n",
              top, near_old_top, high, worst);
  EXPECT_NEAR(top, 1.6, 0.05);
  EXPECT_GT(near_old_top, 0.3);
  EXPECT_GT(high, 10);
  EXPECT_LT(worst, 0.02);
}

// The swap of Human/9's hands for Human/3's, through the executable (`extra`: more options).
struct FoldCase {
  fs::path out, json;
  std::string args;
};
FoldCase human9_hands_from_human3(const fs::path& psb, const fs::path& dir, const std::string& extra) {
  const Mesh input = load_mesh(psb / "Human/9.off");
  const std::string sel = selection_file(dir, "hands.txt", input.label_vertices(input.labels().find("hand")));
  FoldCase c;
  c.out = dir / "swapped.off";
  c.json = dir / "swap.json";
  c.args = "swap --mesh " + (psb / "Human/9.off").string() + " --selection " + sel + " --target " +
           (psb / "Human/3.off").string() + " --method heat " + extra + " --cache-dir " + (dir / "cache").string() +
           " --out " + c.out.string() + " --json " + c.json.string();
  return c;
}

// Human/9's hands from Human/3 used to fold (the donor hands were aligned turned over, into the
// coarse forearm) even with the widened seam band; since the alignment keeps the new part on the
// removed part's side the result is clean and written.
TEST(CliSwap, FormerlyFoldedHandsComeOutClean) {
  const auto psb = test::psb_dir();
  if (psb.empty()) GTEST_SKIP() << "no PSB data";
  const FoldCase c = human9_hands_from_human3(psb, test::temp_dir("cli_swap_folded"), "");
  const auto r = test::run_graft(c.args);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(test::read_file(c.json));
  EXPECT_EQ(j["self_intersections"], 0);
  EXPECT_TRUE(fs::exists(c.out));
  EXPECT_TRUE(fs::exists(psb_labels_path(c.out)));
  for (const char* key : {"max_dihedral_deg", "mean_dihedral_deg"}) EXPECT_TRUE(j["seam"].contains(key)) << key;
}

// Without the seam re-meshing the bridge between Human/9's coarse wrists and Human/3's hands
// intersects itself: the refusal (exit 1, the JSON report with "written": false, no mesh, no
// labels) and --allow-self-intersections (written, the count reported).
TEST(CliSwap, FoldedResultWithoutRemeshingIsRefusedUnlessAllowed) {
  const auto psb = test::psb_dir();
  if (psb.empty()) GTEST_SKIP() << "no PSB data";
  const FoldCase c = human9_hands_from_human3(psb, test::temp_dir("cli_swap_folded_no_remesh"), "--no-remesh");
  const auto r = test::run_graft(c.args);
  const auto j = nlohmann::json::parse(test::read_file(c.json));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("intersects itself"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("--allow-self-intersections"), std::string::npos) << r.err;
  EXPECT_GT(j["self_intersections"].get<int>(), 0);
  EXPECT_EQ(j["written"], false);
  EXPECT_FALSE(fs::exists(c.out));
  EXPECT_FALSE(fs::exists(psb_labels_path(c.out)));
  const auto allowed = test::run_graft(c.args + " --allow-self-intersections");
  EXPECT_EQ(allowed.exit_code, 0) << allowed.err;
  EXPECT_TRUE(fs::exists(c.out));
  EXPECT_GT(nlohmann::json::parse(test::read_file(c.json))["self_intersections"].get<int>(), 0);
}

TEST(CliSwap, BadInputsFailCleanlyAndWriteNothing) {
  const fs::path dir = test::temp_dir("cli_swap_bad");
  const fs::path a = write_labeled_sphere(dir, "a"), b = write_labeled_sphere(dir, "b"),
                 open = write_labeled_sphere(dir, "open", true);
  const Mesh ma = load_mesh(a);
  std::vector<int> all(ma.num_vertices());
  for (int v = 0; v < ma.num_vertices(); ++v) all[v] = v;
  const Mesh mo = load_mesh(open);
  const std::vector<int> rim = boundary_loops(mo).at(0);
  selection_file(dir, "rim.txt", {rim[0]});
  // A target whose labels are other names: nothing on it has the selection's meaning.
  Mesh other = load_mesh(b);
  Labels renamed = other.labels();
  renamed.names = {"wing", "fuselage"};
  other.set_labels(renamed);
  const fs::path foreign = dir / "foreign.off";
  save_mesh(other, foreign);
  save_psb_labels(other.labels(), psb_labels_path(foreign));
  const fs::path out = dir / "out.off";
  const std::string common = " --method heat --cache-dir " + (dir / "cache").string() + " --out " + out.string();
  struct Bad {
    const char* what;
    std::string args;
    const char* message;
  };
  const Bad cases[] = {
      {"empty selection",
       "--mesh " + a.string() + " --selection " + selection_file(dir, "empty.txt", {}) + " --target " + b.string(),
       "empty"},
      {"whole mesh",
       "--mesh " + a.string() + " --selection " + selection_file(dir, "all.txt", all) + " --target " + b.string(),
       "whole mesh"},
      {"target without a matching region",
       "--mesh " + a.string() + " --selection " + selection_file(dir, "cap.txt", {0, 1, 2, 3, 4, 5}) + " --target " +
           foreign.string(),
       "the target has none of the labels the selection lies on"},
      {"touches a border",
       "--mesh " + open.string() + " --selection " + (dir / "rim.txt").string() + " --target " + b.string() +
           " --region " + selection_file(dir, "cap.txt", {0, 1, 2, 3, 4, 5}),
       "boundary"},
      {"empty region",
       "--mesh " + a.string() + " --selection " + selection_file(dir, "one.txt", {0, 1, 2}) + " --target " +
           b.string() + " --region " + (dir / "empty.txt").string(),
       "empty"},
      {"region is a whole closed mesh",
       "--mesh " + a.string() + " --selection " + (dir / "one.txt").string() + " --target " + b.string() +
           " --region " + (dir / "all.txt").string(),
       "whole closed component"},
  };
  for (const auto& c : cases) {
    const auto r = test::run_graft("swap " + c.args + common);
    EXPECT_EQ(r.exit_code, 1) << c.what << ": " << r.err;
    EXPECT_NE(r.err.find("error:"), std::string::npos) << c.what << ": " << r.err;
    EXPECT_NE(r.err.find(c.message), std::string::npos) << c.what << ": " << r.err;
    EXPECT_FALSE(fs::exists(out)) << c.what;
    EXPECT_FALSE(fs::exists(psb_labels_path(out))) << c.what;
  }
}

}  // namespace
}  // namespace graft
