// Learned labeling (docs/LABELING.md) end to end through the real executable: labels learned from
// the generated bipeds make an unlabeled biped usable for `graft query` and `graft swap`.
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <map>
#include <set>

#include "core/label/model.hpp"
#include "core/mesh/io.hpp"
#include "tests/support/test_support.hpp"

namespace graft {
namespace {

using test::run_graft;

using test::q;

void copy_labeled(const fs::path& mesh, const fs::path& dir) {
  fs::create_directories(dir);
  fs::copy_file(mesh, dir / mesh.filename());
  fs::copy_file(psb_labels_path(mesh), dir / psb_labels_path(mesh).filename());
}

std::vector<double> face_areas(const Mesh& m) {
  const Surface s = m.to_surface();
  std::vector<double> a;
  for (const Tri& t : s.faces)
    a.push_back(0.5 * (s.vertices[t[1]] - s.vertices[t[0]]).cross(s.vertices[t[2]] - s.vertices[t[0]]).norm());
  return a;
}

// Face labels as indices of a shared name space (by label_key), so that two label files with
// their own name orders compare.
std::vector<int> keyed(const Labels& l, std::map<std::string, int>& space) {
  std::vector<int> out;
  for (int f : l.face) {
    if (f < 0) {
      out.push_back(-1);
      continue;
    }
    out.push_back(space.emplace(label_key(l.names[f]), static_cast<int>(space.size())).first->second);
  }
  return out;
}

// Fractions of `found` inside `truth` (precision) and of `truth` inside `found` (recall).
std::pair<double, double> overlap(const std::vector<int>& found, const std::vector<int>& truth) {
  const std::set<int> t(truth.begin(), truth.end());
  std::size_t both = 0;
  for (int v : std::set<int>(found.begin(), found.end())) both += t.count(v);
  return {found.empty() ? 0.0 : double(both) / std::set<int>(found.begin(), found.end()).size(),
          t.empty() ? 0.0 : double(both) / t.size()};
}

// Checks a `graft swap` run: exit 0, a closed manifold single-component mesh written with a
// label for every face, the parts of a biped among its labels.
void expect_swap_written(const test::RunResult& r, const fs::path& out, const fs::path& json) {
  ASSERT_EQ(r.exit_code, 0) << r.err;
  ASSERT_TRUE(fs::exists(out));
  ASSERT_TRUE(fs::exists(psb_labels_path(out)));
  const auto j = nlohmann::json::parse(test::read_file(json));
  EXPECT_EQ(j["out"], out.string());
  EXPECT_EQ(j["components"], 1);
  EXPECT_EQ(j["boundary_loops"], 0);
  EXPECT_EQ(j["manifold"], true);
  EXPECT_EQ(j["self_intersections"], 0);
  const Mesh back = load_mesh(out, {true, std::nullopt, true});
  EXPECT_EQ(back.num_faces(), j["faces"].get<int>());
  EXPECT_EQ(back.num_vertices(), j["vertices"].get<int>());
  for (const char* part : {"head", "torso", "hand", "foot"}) EXPECT_GE(back.labels().find(part), 0) << part;
  for (int f : back.labels().face) ASSERT_GE(f, 0);
}

TEST(CliLabelEndToEnd, LearnedLabelsOfAHeldOutBipedServeQueryAndSwap) {
  const fs::path gen = fs::path(GRAFT_DEFAULT_DB) / "biped";
  std::vector<fs::path> bipeds;  // the low-resolution ones (the _hi files are the same creatures)
  if (fs::is_directory(gen))
    for (const auto& e : fs::directory_iterator(gen)) {
      const std::string name = e.path().filename().string();
      if (e.path().extension() == ".off" && name.size() > 7 && name.substr(name.size() - 7) == "_lo.off")
        bipeds.push_back(e.path());
    }
  if (bipeds.size() < 4) GTEST_SKIP() << "no generated default database at " << GRAFT_DEFAULT_DB;
  std::sort(bipeds.begin(), bipeds.end());
  const fs::path held = bipeds.back();  // biped_05_lo: no _hi twin, so nothing of it is trained on
  const std::string stem = held.stem().string();
  const auto dir = test::temp_dir("cli_label_e2e");

  // 1. Train on every other biped (fewer rounds and faces than the defaults 250 and 4000: about the
  // same accuracy here at less than half the CPU time).
  for (std::size_t i = 0; i + 1 < bipeds.size(); ++i) copy_labeled(bipeds[i], dir / "train");
  auto r = run_graft("label train --db " + q(dir / "train") + " --out " + q(dir / "biped.model.json") +
                     " --rounds 100 --faces-per-mesh 1500");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("on " + std::to_string(bipeds.size() - 1) + " meshes"), std::string::npos) << r.out;

  // 2. The held-out biped without its labels, labeled by the model.
  fs::create_directories(dir / "db");
  fs::copy_file(held, dir / "db" / held.filename());
  const fs::path mesh = dir / "db" / held.filename();
  ASSERT_FALSE(load_mesh(mesh).has_labels());
  r = run_graft("label apply --model " + q(dir / "biped.model.json") + " " + q(mesh) + " --out " +
                q(psb_labels_path(mesh)));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const Mesh labeled = load_mesh(mesh, {true, std::nullopt, true});
  const Mesh truth = load_mesh(held, {true, std::nullopt, true});
  ASSERT_EQ(labeled.num_faces(), truth.num_faces());

  // Against its true labels: the area-weighted fraction of correct faces, and Eq. 5 of van Kaick
  // et al. 2011 for the pair (held-out, held-out) -- whether two faces share a predicted label exactly when
  // they share a true one. The measured figures: docs/LABELING.md, "End to end".
  std::map<std::string, int> space;
  const std::vector<int> want = keyed(truth.labels(), space), got = keyed(labeled.labels(), space);
  const std::vector<double> area = face_areas(truth);
  const double acc = label::labeling_accuracy(area, want, got);
  const double eq5 = label::pair_accuracy(area, want, got, area, want, got);
  std::printf("held-out %s (%d faces): %.3f faces correct, Eq. 5 %.3f\n", stem.c_str(), truth.num_faces(), acc, eq5);
  EXPECT_GT(acc, 0.90);
  EXPECT_GT(eq5, 0.92);
  for (const auto& name : truth.labels().names) EXPECT_GE(labeled.labels().find(name), 0) << name << " never labeled";

  // 3. A database of the newly labeled biped and three others; query with its (learned) hands.
  for (int i = 0; i < 3; ++i) copy_labeled(bipeds[i], dir / "db");
  const std::vector<int> hands = labeled.label_vertices(labeled.labels().find("hand"));
  ASSERT_FALSE(hands.empty());
  save_selection(hands, dir / "hands.txt");
  const std::string indexing = " --method heat --cache-dir " + q(dir / "cache");
  r = run_graft("query --db " + q(dir / "db") + " --mesh " + q(mesh) + " --selection " + q(dir / "hands.txt") +
                indexing + " --json " + q(dir / "query.json"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto qj = nlohmann::json::parse(test::read_file(dir / "query.json"));
  ASSERT_EQ(qj["results"].size(), 4u);
  int others = 0;
  for (const auto& res : qj["results"]) {
    if (res["is_source"].get<bool>()) {
      EXPECT_EQ(res["mesh"], mesh.string());
      continue;
    }
    ++others;
    // On each other biped: both hands found, and what is found is (nearly all) their true hands
    // (measured: precision 0.955-1.0, recall 0.988-1.0).
    const Mesh other = load_mesh(res["mesh"].get<std::string>());
    const auto [precision, recall] =
        overlap(res["selected"].get<std::vector<int>>(), other.label_vertices(other.labels().find("hand")));
    std::printf("query on %s: %zu regions, precision %.3f recall %.3f\n", res["mesh"].get<std::string>().c_str(),
                res["regions"].size(), precision, recall);
    EXPECT_GE(res["regions"].size(), 2u) << res["mesh"];
    EXPECT_GT(precision, 0.8) << res["mesh"];
    EXPECT_GT(recall, 0.8) << res["mesh"];
  }
  EXPECT_EQ(others, 3);

  // 4. Swaps from and to the newly labeled biped: its learned head replaced by another biped's,
  // and another biped's head replaced by the region the query finds on it.
  const fs::path other = dir / "db" / bipeds[0].filename();
  const Mesh other_mesh = load_mesh(other);
  save_selection(labeled.label_vertices(labeled.labels().find("head")), dir / "head.txt");
  save_selection(other_mesh.label_vertices(other_mesh.labels().find("head")), dir / "other_head.txt");
  fs::create_directories(dir / "swap");
  r = run_graft("swap --mesh " + q(mesh) + " --selection " + q(dir / "head.txt") + " --target " + q(other) + " --db " +
                q(dir / "db") + indexing + " --out " + q(dir / "swap" / "from.off") + " --json " +
                q(dir / "swap" / "from.json"));
  expect_swap_written(r, dir / "swap" / "from.off", dir / "swap" / "from.json");
  r = run_graft("swap --mesh " + q(other) + " --selection " + q(dir / "other_head.txt") + " --target " + q(mesh) +
                " --db " + q(dir / "db") + indexing + " --out " + q(dir / "swap" / "to.off") + " --json " +
                q(dir / "swap" / "to.json"));
  expect_swap_written(r, dir / "swap" / "to.off", dir / "swap" / "to.json");
}

// Joint labeling (Sec. 5) of two bipeds neither of which is trained on: `graft label pair` with
// a model whose assignment classifier and nu come from `graft label train`. Both labelings are
// right and the parts correspond: Eq. 5 of the pair against the true labels.
TEST(CliLabelEndToEnd, JointLabelingOfTwoHeldOutBipedsMatchesTheirParts) {
  const fs::path gen = fs::path(GRAFT_DEFAULT_DB) / "biped";
  std::vector<fs::path> bipeds;
  if (fs::is_directory(gen))
    for (const auto& e : fs::directory_iterator(gen)) {
      const std::string name = e.path().filename().string();
      if (e.path().extension() == ".off" && name.size() > 7 && name.substr(name.size() - 7) == "_lo.off")
        bipeds.push_back(e.path());
    }
  if (bipeds.size() < 5) GTEST_SKIP() << "no generated default database at " << GRAFT_DEFAULT_DB;
  std::sort(bipeds.begin(), bipeds.end());
  const auto dir = test::temp_dir("cli_label_e2e_pair");
  for (std::size_t i = 0; i + 2 < bipeds.size(); ++i) copy_labeled(bipeds[i], dir / "train");
  auto r = run_graft("label train --db " + q(dir / "train") + " --out " + q(dir / "biped.model.json") +
                     " --rounds 100 --faces-per-mesh 1500");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find(", nu "), std::string::npos) << r.out;
  const fs::path a = bipeds[bipeds.size() - 2], b = bipeds.back();
  fs::create_directories(dir / "query");
  for (const fs::path& p : {a, b}) fs::copy_file(p, dir / "query" / p.filename());
  r = run_graft("label pair --model " + q(dir / "biped.model.json") + " " + q(dir / "query" / a.filename()) + " " +
                q(dir / "query" / b.filename()) + " --out-dir " + q(dir / "pair"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto corr = nlohmann::json::parse(test::read_file(dir / "pair" / "correspondence.json"));
  EXPECT_GT(corr["inter_mesh_arcs"].get<int>(), 0);
  const Mesh ta = load_mesh(a, {true, std::nullopt, true}), tb = load_mesh(b, {true, std::nullopt, true});
  const Labels la = read_psb_labels(corr["labels_a"].get<std::string>(), ta.num_faces());
  const Labels lb = read_psb_labels(corr["labels_b"].get<std::string>(), tb.num_faces());
  std::map<std::string, int> space;
  const std::vector<int> wa = keyed(ta.labels(), space), wb = keyed(tb.labels(), space);
  const std::vector<int> ga = keyed(la, space), gb = keyed(lb, space);
  const std::vector<double> aa = face_areas(ta), ab = face_areas(tb);
  const double acc_a = label::labeling_accuracy(aa, wa, ga), acc_b = label::labeling_accuracy(ab, wb, gb);
  const double eq5 = label::pair_accuracy(aa, wa, ga, ab, wb, gb);
  std::printf("joint %s + %s (nu %g, %d arcs): %.3f and %.3f faces correct, Eq. 5 %.3f\n", a.stem().c_str(),
              b.stem().c_str(), corr["nu"].get<double>(), corr["inter_mesh_arcs"].get<int>(), acc_a, acc_b, eq5);
  EXPECT_GT(acc_a, 0.9);
  EXPECT_GT(acc_b, 0.9);
  EXPECT_GT(eq5, 0.92);
  // Every true part of either biped is a matched part of the correspondence.
  std::set<std::string> matched;
  for (const auto& p : corr["parts"])
    if (p["matched"].get<bool>()) matched.insert(label_key(p["label"].get<std::string>()));
  std::set<std::string> used;
  for (const Mesh* m : {&ta, &tb})
    for (int f : m->labels().face) {
      if (f >= 0) used.insert(label_key(m->labels().names[f]));
    }
  EXPECT_GE(used.size(), 4u);
  for (const auto& name : used) EXPECT_TRUE(matched.count(name)) << name;
}

}  // namespace
}  // namespace graft
