#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <set>

#include "core/mesh/io.hpp"
#include "core/mesh/topology.hpp"
#include "core/select/brush.hpp"
#include "core/select/ellipsoid.hpp"
#include "core/select/evaluate.hpp"
#include "core/select/landmarks.hpp"
#include "core/select/query.hpp"
#include "core/synth/canonical.hpp"
#include "core/util/error.hpp"
#include "tests/support/test_support.hpp"

namespace graft::select {
namespace {

// A sphere labeled in four bands by height: the descriptor then varies smoothly with height.
Mesh banded(int sub, double squash = 1.0) {
  Surface s = test::icosphere(sub);
  for (auto& p : s.vertices) p.z() *= squash;
  Mesh m = Mesh::from_surface(s, "banded");
  Labels l;
  l.names = {"cap", "upper", "lower", "base"};
  for (const Tri& t : s.faces) {
    const double z = (s.vertices[t[0]].z() + s.vertices[t[1]].z() + s.vertices[t[2]].z()) / (3 * squash);
    l.face.push_back(z > 0.6 ? 0 : z > 0 ? 1 : z > -0.6 ? 2 : 3);
  }
  m.set_labels(l);
  return m;
}

TEST(SelectBrush, DiskStaysOnTheSurfaceAndIsRound) {
  const Mesh m = Mesh::from_surface(test::icosphere(4), "sphere");
  SurfacePoint p;
  p.face = 0;
  const Vec3 c = position(m, p);
  const auto disk = brush_disk(m, p, 0.3);
  ASSERT_FALSE(disk.empty());
  const Surface s = m.to_surface();
  for (int v : disk) EXPECT_LT((s.vertices[v] - c).norm(), 0.3);
  // Every vertex within 0.25 is inside (the rim is round, not an edge-graph polygon).
  Selection sel(disk);
  for (int v = 0; v < s.num_vertices(); ++v) {
    if ((s.vertices[v] - c).norm() < 0.25) {
      EXPECT_TRUE(sel.contains(v)) << v;
    }
  }
  // A tiny radius still paints the nearest corner.
  EXPECT_EQ(brush_disk(m, p, 1e-9).size(), 1u);
  EXPECT_THROW(brush_disk(m, SurfacePoint{m.num_faces(), {}}, 0.1), InputError);
}

TEST(SelectBrush, AddAndErase) {
  Selection s({5, 1, 3});
  s.add({2, 3});
  EXPECT_EQ(s.vertices(), (std::vector<int>{1, 2, 3, 5}));
  s.erase({1, 5, 9});
  EXPECT_EQ(s.vertices(), (std::vector<int>{2, 3}));
}

TEST(SelectEllipsoid, HypersphereEnclosesTheSelection) {
  Eigen::MatrixXd d(4, 2);
  d << 0, 0, 2, 0, 0, 2, 9, 9;
  const Ellipsoid e = hypersphere(d, {0, 1, 2});
  EXPECT_NEAR(e.center[0], 2.0 / 3, 1e-12);
  const double r = std::sqrt(std::pow(2 - 2.0 / 3, 2) + std::pow(2.0 / 3, 2));
  EXPECT_NEAR(e.axes[0], r, 1e-12);
  EXPECT_NEAR(e.axes[1], r, 1e-12);
  for (int v : {0, 1, 2}) EXPECT_LE(e.q(d.data() + v, d.rows()), 1.0 + 1e-12);
  EXPECT_GT(e.q(d.data() + 3, d.rows()), 1.0);
  EXPECT_THROW(hypersphere(d, {}), InputError);
  EXPECT_THROW(hypersphere(d, {7}), InputError);
}

TEST(SelectEllipsoid, InfiniteDimensionsAreUnconstrained) {
  Eigen::MatrixXd d(3, 2);
  const double inf = std::numeric_limits<double>::infinity();
  d << 0, inf, 1, inf, 5, inf;
  const Ellipsoid e = hypersphere(d, {0, 1});
  EXPECT_TRUE(std::isinf(e.axes[1]));
  // The farthest selected vertex lies on the sphere (q = 1), the nearer one inside.
  EXPECT_NEAR(e.q(d.data(), d.rows()), 1.0, 1e-12);
  // p = 0.5 and r = 0.5: the row at 1 is on the sphere too, the row at 5 is 9 radii out (q = 81).
  EXPECT_NEAR(e.q(d.data() + 1, d.rows()), 1.0, 1e-12);
  EXPECT_NEAR(e.q(d.data() + 2, d.rows()), 81.0, 1e-9);
  Eigen::MatrixXd all_inf = Eigen::MatrixXd::Constant(2, 2, inf);
  EXPECT_THROW(hypersphere(all_inf, {0}), InputError);
}

// The fitted ellipsoid separates the selection from its ring better than the hypersphere.
TEST(SelectEllipsoid, FitKeepsABeltSeparatedFromItsRing) {
  const Mesh m = banded(4);
  semantic::Database db;
  const auto& entry = db.add(std::make_shared<Mesh>(m), {geodesic::Method::Heat, false, {}, 0, {}});
  (void)entry;
  const QueryIndex index(db);
  // A belt across the border between "upper" and "lower": on a sphere banded by height the
  // descriptor depends on height alone, so a belt (not a disk) is what it can separate.
  const Surface s = m.to_surface();
  std::vector<int> selection;
  for (int v = 0; v < s.num_vertices(); ++v) {
    if (std::abs(s.vertices[v].z()) < 0.2) selection.push_back(v);
  }
  const auto ring = k_ring(m, selection, 3);
  const auto& d = index.descriptor(0);
  // On a sphere banded by height the descriptor depends on height alone, so only ring vertices
  // above or below the selection's heights can be told apart from it.
  double zlo = 1, zhi = -1;
  for (int v : selection) {
    zlo = std::min(zlo, s.vertices[v].z());
    zhi = std::max(zhi, s.vertices[v].z());
  }
  std::vector<int> separable;
  for (int v : ring) {
    if (s.vertices[v].z() < zlo - 1e-9 || s.vertices[v].z() > zhi + 1e-9) separable.push_back(v);
  }
  ASSERT_GT(separable.size(), 10u);
  auto errors = [&](const Ellipsoid& e) {
    int wrong = 0;
    for (int v : selection) wrong += e.q(d.data() + v, d.rows()) >= 1.0;
    for (int v : separable) wrong += e.q(d.data() + v, d.rows()) < 1.0;
    return wrong;
  };
  const Ellipsoid h = hypersphere(d, selection);
  const Ellipsoid e = fit_ellipsoid(m, d, selection);
  EXPECT_GT(e.evaluations, 0);
  EXPECT_LE(errors(e), errors(h)) << "ellipsoid " << errors(e) << " vs hypersphere " << errors(h);
  EXPECT_LE(errors(e), static_cast<int>(selection.size() + separable.size()) / 10)
      << errors(e) << " of " << selection.size() << " selected + " << separable.size() << " separable ring vertices";
  EXPECT_EQ(separable.size(), ring.size());
}

TEST(SelectQuery, FindsTheSameBandOnAnotherMeshAndRejectsByBoundingBox) {
  const auto cache = test::temp_dir("select_query_cache");
  semantic::DatabaseOptions opt;
  opt.method = geodesic::Method::Heat;
  opt.cache_dir = cache;
  semantic::Database db;
  db.add(std::make_shared<Mesh>(banded(4)), opt);
  db.add(std::make_shared<Mesh>(banded(3, 1.3)), opt);  // another resolution and shape
  const QueryIndex index(db);
  const Mesh& source = *db.entries()[0].mesh;
  const auto selection = vertices_with_label(source, "cap");
  const Ellipsoid e = fit_ellipsoid(source, index.descriptor(0), selection);
  const auto results = index.query(e);
  ASSERT_EQ(results.size(), 2u);
  const Mesh& target = *db.entries()[1].mesh;
  const double iou = weighted_iou(results[1].selected, vertices_with_label(target, "cap"), index.vertex_areas(1));
  EXPECT_GT(iou, 0.8);
  ASSERT_EQ(results[1].regions.size(), 1u);
  EXPECT_GT(results[1].regions[0].area, 0.0);
  // An ellipsoid far from every descriptor: both meshes rejected by the box test.
  Ellipsoid far = e;
  for (int i = 0; i < far.dims(); ++i) far.center[i] += 50.0;
  for (const auto& r : index.query(far)) {
    EXPECT_TRUE(r.rejected);
    EXPECT_TRUE(r.selected.empty());
  }
}

// The discriminating test: on real PSB Humans, part retrieval with the fitted ellipsoid is
// clearly better than with the hypersphere it starts from (METHOD §5, §6).
TEST(SelectEvaluate, EllipsoidBeatsHypersphereOnPsbHumans) {
  const auto psb = test::psb_dir();
  if (psb.empty()) GTEST_SKIP() << "../shared/data/psb is absent";
  semantic::DatabaseOptions opt;
  opt.method = geodesic::Method::Heat;
  opt.cache_dir = test::temp_dir("select_eval_cache");
  const auto db = semantic::Database::open(psb / "Human", opt);
  const QueryIndex index(db);
  std::vector<std::string> group(db.entries().size(), "Human");
  ScoreTable scores;
  // The paper's answer (q < 1): what the energies were compared on.
  evaluate_part_retrieval(index, group, default_retrievers(), FitOptions{}, AnswerOptions{Extent::Ellipsoid}, scores);
  auto mean = [&](const std::string& r) {
    double sum = 0;
    int n = 0;
    for (auto& [label, sc] : scores[r]["Human"]) {
      sum += sc.mean();
      ++n;
    }
    return sum / n;
  };
  const double sphere = mean("hypersphere"), ellipsoid = mean("ellipsoid/code"), balanced = mean("ellipsoid/balanced");
  std::printf("PSB Human part retrieval IoU: hypersphere %.3f, code reading %.3f, paper reading %.3f, balanced %.3f\n",
              sphere, ellipsoid, mean("ellipsoid/paper"), balanced);
  EXPECT_GT(ellipsoid, sphere + 0.05);
  EXPECT_GT(ellipsoid, 0.75);
  // Graft's energy clearly beats the author's (docs/RETRIEVAL.md).
  EXPECT_GT(balanced, ellipsoid + 0.05);
  EXPECT_NEAR(mean("same-label"), 1.0, 1e-12);
}

// The balanced energy: zero when every selected vertex is within the inner margin and every ring
// vertex beyond the outer one; each class weighs the same whatever its vertex count.
TEST(SelectEllipsoid, BalancedEnergyHingesAndBalancesTheClasses) {
  Eigen::MatrixXd d(3, 1);
  d << 0.2, 0.4, 3.0;  // two selected vertices, one ring vertex
  Eigen::VectorXd w(3);
  w << 0.5, 0.5, 1.0;
  const Eigen::VectorXd p = Eigen::VectorXd::Zero(1), a = Eigen::VectorXd::Ones(1);
  // sqrt(q) = 0.2, 0.4 <= 1 - 0.5 and 3 >= 1 + 0.5: nothing to pay.
  EXPECT_DOUBLE_EQ(balanced_energy(d, w, 2, p, a, 0.5, 0.0, 1.0), 0.0);
  // margin 0.7: the second selected vertex pays (0.4 - 0.3)^2 with its weight 0.5.
  EXPECT_NEAR(balanced_energy(d, w, 2, p, a, 0.7, 0.0, 1.0), 0.5 * 0.01, 1e-12);
  // A ring vertex inside pays (1 + m - sqrt(q))^2 with the ring's whole weight.
  d(2, 0) = 0.5;
  EXPECT_NEAR(balanced_energy(d, w, 2, p, a, 0.5, 0.0, 1.0), 1.0, 1e-12);
  // Duplicating the ring vertex with the weights renormalized changes nothing.
  Eigen::MatrixXd d2(4, 1);
  d2 << 0.2, 0.4, 0.5, 0.5;
  Eigen::VectorXd w2(4);
  w2 << 0.5, 0.5, 0.5, 0.5;
  EXPECT_NEAR(balanced_energy(d2, w2, 2, p, a, 0.5, 0.0, 1.0), 1.0, 1e-12);
  // The growth reward lowers the energy of larger axes.
  EXPECT_LT(balanced_energy(d, w, 2, p, 2 * a, 0.0, 0.1, 1.0), balanced_energy(d, w, 2, p, 2 * a, 0.0, 0.0, 1.0));
}

// The banded sphere's descriptor and a belt painted around z = 0.3, for the fits below.
struct PaintedBelt {
  Mesh m = banded(4);
  semantic::Database db;
  std::unique_ptr<QueryIndex> index;
  std::vector<int> selection;
  PaintedBelt() {
    db.add(std::make_shared<Mesh>(m), {geodesic::Method::Heat, false, {}, 0, {}});
    index = std::make_unique<QueryIndex>(db);
    const Surface s = m.to_surface();
    for (int v = 0; v < s.num_vertices(); ++v) {
      if (std::abs(s.vertices[v].z() - 0.3) < 0.15) selection.push_back(v);
    }
  }
};

// Balanced fit on a belt: every selected vertex ends inside, and the fit is cheap.
TEST(SelectEllipsoid, BalancedFitSeparatesABeltInFewEvaluations) {
  const PaintedBelt belt;
  const Mesh& m = belt.m;
  const std::vector<int>& selection = belt.selection;
  const auto& d = belt.index->descriptor(0);
  FitOptions opt;
  opt.energy = Energy::Balanced;
  const Ellipsoid e = fit_ellipsoid(m, d, selection, opt);
  int outside = 0;
  for (int v : selection) outside += e.q(d.data() + v, d.rows()) >= 1.0;
  EXPECT_LE(outside, static_cast<int>(selection.size()) / 20);
  int ring_inside = 0;
  const auto ring = k_ring(m, selection, 3);
  for (int v : ring) ring_inside += e.q(d.data() + v, d.rows()) < 1.0;
  EXPECT_LT(ring_inside, static_cast<int>(ring.size()) / 2);
  EXPECT_GT(e.evaluations, 0);
  EXPECT_LT(e.evaluations, 1500);
  EXPECT_EQ(parse_energy("balanced"), Energy::Balanced);
  EXPECT_THROW(parse_energy("nope"), InputError);
}

// The extent prior: no fitted axis beyond the prior times the spread of the painting and its
// ring in that dimension plus the floor, where without it the dimensions that do not separate
// the belt from its ring grow to their bound.
TEST(SelectEllipsoid, ExtentPriorBoundsEveryAxisByThePaintingsSpread) {
  const PaintedBelt belt;
  const Mesh& m = belt.m;
  const std::vector<int>& selection = belt.selection;
  const auto& d = belt.index->descriptor(0);
  std::vector<int> rows = selection;
  for (int v : k_ring(m, selection, 3)) rows.push_back(v);
  FitOptions opt;
  opt.extent_prior = 0.0;
  const Ellipsoid free_fit = fit_ellipsoid(m, d, selection, opt);
  opt.extent_prior = 1.0;
  opt.extent_floor = 0.01;
  const Ellipsoid e = fit_ellipsoid(m, d, selection, opt);
  int loosened = 0;
  for (int i = 0; i < e.dims(); ++i) {
    if (!std::isfinite(e.axes[i])) continue;
    double spread = 0.0;
    for (int v : rows) spread = std::max(spread, std::abs(d(v, i) - e.center[i]));
    EXPECT_LE(e.axes[i], spread + opt.extent_floor + 1e-6) << "dimension " << i;
    loosened += free_fit.axes[i] > spread + opt.extent_floor + 1e-6;
  }
  EXPECT_GT(loosened, 0) << "the unconstrained fit should leave some axis beyond the prior";
}

// A target without one of the ellipsoid's labels: Skip leaves the dimension out, Far counts it as
// far away; a target with none of the ellipsoid's labels retrieves nothing either way.
TEST(SelectQuery, AbsentLabelsSkipOrFar) {
  auto relabel = [](Mesh m, std::vector<std::string> names) {
    Labels l = m.labels();
    l.names = std::move(names);
    m.set_labels(l);
    return m;
  };
  semantic::DatabaseOptions opt;
  opt.method = geodesic::Method::Heat;
  opt.use_cache = false;
  semantic::Database db;
  db.add(std::make_shared<Mesh>(banded(3)), opt);
  // The same sphere whose "base" band is called something else: "base" is absent on it.
  db.add(std::make_shared<Mesh>(relabel(banded(3), {"cap", "upper", "lower", "foot"})), opt);
  // And one sharing no label at all.
  db.add(std::make_shared<Mesh>(relabel(banded(3), {"a", "b", "c", "d"})), opt);
  const Mesh& source = *db.entries()[0].mesh;
  const auto cap = vertices_with_label(source, "cap");
  const QueryIndex skip(db, semantic::kDefaultNormalization, AbsentLabel::Skip);
  const QueryIndex far(db, semantic::kDefaultNormalization, AbsentLabel::Far);
  const Ellipsoid e = fit_ellipsoid(source, skip.descriptor(0), cap);
  const auto truth = vertices_with_label(*db.entries()[1].mesh, "cap");
  // The cap is far from the base on the source, so counting the absent base as far still finds it.
  EXPECT_GT(weighted_iou(far.query_entry(e, 1), truth, far.vertex_areas(1)), 0.8);
  // Skip leaves the base out of q: on the same geometry it retrieves exactly what the ellipsoid
  // without its base axis retrieves on the source. (How much that costs depends on how much the
  // fit leans on the base: IoU 0.72 with the default margin 0.2, which uses every separating
  // label, 0.8+ with the margin 0.9 that leaned on d_cap = 0 alone; docs/RETRIEVAL.md.)
  const auto& space = db.label_space();
  const long base_dim = std::find(space.begin(), space.end(), "base") - space.begin();
  ASSERT_LT(base_dim, static_cast<long>(space.size()));
  ASSERT_TRUE(std::isfinite(e.axes[base_dim]));
  Ellipsoid without_base = e;
  without_base.axes[base_dim] = std::numeric_limits<double>::infinity();
  EXPECT_EQ(skip.query_entry(e, 1), skip.query_entry(without_base, 0));
  std::printf("cap with the base skipped: IoU %.3f\n",
              weighted_iou(skip.query_entry(e, 1), truth, skip.vertex_areas(1)));
  // An ellipsoid hugging the base: Far finds nothing where the base is absent, Skip falls back on
  // the other labels.
  const auto base = vertices_with_label(source, "base");
  const Ellipsoid b = fit_ellipsoid(source, skip.descriptor(0), base);
  EXPECT_TRUE(far.query_entry(b, 1).empty());
  EXPECT_FALSE(skip.query_entry(b, 1).empty());
  EXPECT_TRUE(skip.query_entry(e, 2).empty());
  EXPECT_TRUE(far.query_entry(e, 2).empty());
  EXPECT_EQ(parse_absent("far"), AbsentLabel::Far);
  EXPECT_THROW(parse_absent("nope"), InputError);
}

TEST(SelectQuery, DatabaseWithoutLabeledMeshIsAnError) {
  semantic::Database db;
  db.add(std::make_shared<Mesh>(Mesh::from_surface(test::icosphere(1))));
  const QueryIndex index(db);
  Ellipsoid e;
  EXPECT_THROW(index.query(e), InputError);
}

TEST(SelectEvaluate, WeightedIou) {
  const std::vector<double> area = {1, 1, 2, 4};
  EXPECT_DOUBLE_EQ(weighted_iou({0, 1}, {0, 1}, area), 1.0);
  EXPECT_DOUBLE_EQ(weighted_iou({0, 2}, {2, 3}, area), 2.0 / 7.0);
  EXPECT_DOUBLE_EQ(weighted_iou({}, {3}, area), 0.0);
}

// METHOD §5 / issue 3: a selection spanning two labels (the wrist: the end of the lowerarm and the
// start of the hand) retrieves the wrist regions of the other generated bipeds (both sides: the
// descriptors cannot tell left from right), not a whole part. Ground truth from the generator's
// canonical coordinates.
TEST(SelectSubpart, WristDiskRetrievesTheWristsOfTheOtherBipeds) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(GRAFT_DEFAULT_DB) / "biped";
  ASSERT_TRUE(fs::is_directory(dir)) << "the build generates " << dir;
  semantic::DatabaseOptions opt;
  opt.method = geodesic::Method::Heat;
  opt.cache_dir = test::temp_dir("select_wrist_cache");
  const auto db = semantic::Database::open(dir, opt);
  const QueryIndex index(db);
  const auto& entries = db.entries();
  std::vector<synth::CanonicalCoords> canon;
  int s = -1;
  for (std::size_t i = 0; i < entries.size(); ++i) {
    const fs::path& p = entries[i].path;
    canon.push_back(synth::read_canonical_csv(p.parent_path() / (p.stem().string() + "_canonical.csv")));
    if (p.stem() == "biped_00_lo") s = static_cast<int>(i);
  }
  ASSERT_GE(s, 0);
  const Mesh& source = *entries[s].mesh;
  // The wrist: the vertex of the left lowerarm's surface nearest its far end.
  const auto& names = canon[s].bone_names;
  const int lowerarm = static_cast<int>(std::find(names.begin(), names.end(), "lowerarm_l") - names.begin());
  ASSERT_LT(lowerarm, static_cast<int>(names.size()));
  int wrist = -1;
  for (int v = 0; v < source.num_vertices(); ++v) {
    const auto& c = canon[s].vertex[v];
    if (c.bone == lowerarm && c.radial > 0.8 && (wrist < 0 || c.t > canon[s].vertex[wrist].t)) wrist = v;
  }
  ASSERT_GE(wrist, 0);
  SurfacePoint center;
  const TriMesh& tri = source.tri();
  const auto fh = *tri.vf_range(TriMesh::VertexHandle(wrist)).begin();
  center.face = fh.idx();
  int corner = 0;
  for (auto vh : tri.fv_range(fh)) {
    if (vh.idx() == wrist) break;
    ++corner;
  }
  center.bary = Vec3::Zero();
  center.bary[corner] = 1.0;
  const double radius = 0.05 * bounding_diagonal(source);
  const std::vector<int> disk = brush_disk(source, center, radius);
  // It spans both labels.
  const int l_arm = source.labels().find("lowerarm"), l_hand = source.labels().find("hand");
  ASSERT_GE(l_arm, 0);
  ASSERT_GE(l_hand, 0);
  const std::vector<int> arm = source.label_vertices(l_arm), hand = source.label_vertices(l_hand);
  int in_arm = 0, in_hand = 0;
  for (int v : disk) {
    in_arm += std::binary_search(arm.begin(), arm.end(), v);
    in_hand += std::binary_search(hand.begin(), hand.end(), v);
  }
  EXPECT_GT(in_arm, static_cast<int>(disk.size()) / 5) << disk.size();
  EXPECT_GT(in_hand, static_cast<int>(disk.size()) / 5) << disk.size();

  const Ellipsoid e = fit_ellipsoid(source, index.descriptor(s), disk);
  double iou_sum = 0, sphere_sum = 0;
  int n = 0;
  const Ellipsoid sphere = hypersphere(index.descriptor(s), disk);
  for (int t = 0; t < static_cast<int>(entries.size()); ++t) {
    if (t == s) continue;
    const Mesh& target = *entries[t].mesh;
    const auto& area = index.vertex_areas(t);
    const std::vector<int> truth = subpart_truth(canon[s], disk, canon[t]);
    const std::vector<int> got = index.query_entry(e, t);
    const double iou = weighted_iou(got, truth, area);
    iou_sum += iou;
    sphere_sum += weighted_iou(index.query_entry(sphere, t), truth, area);
    ++n;
    std::vector<int> parts;
    const std::vector<int> a = vertices_with_label(target, "lowerarm"), h = vertices_with_label(target, "hand");
    std::set_union(a.begin(), a.end(), h.begin(), h.end(), std::back_inserter(parts));
    double got_area = 0, parts_area = 0, truth_area = 0;
    for (int v : got) got_area += area[v];
    for (int v : parts) parts_area += area[v];
    for (int v : truth) truth_area += area[v];
    // Not a whole part: well below lowerarm + hand.
    EXPECT_LT(got_area, 0.5 * parts_area) << entries[t].path;
    EXPECT_GT(iou, 0.3) << entries[t].path << " retrieved " << got_area << " truth " << truth_area;
  }
  ASSERT_GE(n, 5);
  std::printf("wrist disk (%zu vertices): mean IoU %.3f over %d bipeds (hypersphere %.3f)\n", disk.size(), iou_sum / n,
              n, sphere_sum / n);
  EXPECT_GT(iou_sum / n, 0.5);
}

// A sphere with a cap on each side of x labeled "arm" (the same label, as PSB labels both arms),
// the rest "body": a place on one arm has a mirror partner on the other.
Mesh two_arms(int sub, double stretch = 1.0) {
  Surface s = test::icosphere(sub);
  for (auto& p : s.vertices) p.x() *= stretch;
  Mesh m = Mesh::from_surface(s, "two_arms");
  Labels l;
  l.names = {"arm", "body"};
  for (const Tri& t : s.faces) {
    const double x = (s.vertices[t[0]].x() + s.vertices[t[1]].x() + s.vertices[t[2]].x()) / (3 * stretch);
    l.face.push_back(std::abs(x) > 0.5 ? 0 : 1);
  }
  m.set_labels(l);
  return m;
}

double area_of(const std::vector<int>& vertices, const std::vector<double>& area) {
  double a = 0.0;
  for (int v : vertices) a += area[v];
  return a;
}

// The vertex of `mesh` with the largest x.
int extreme_x(const Mesh& mesh, double sign) {
  const TriMesh& tri = mesh.tri();
  int best = 0;
  for (auto vh : tri.vertices()) {
    if (sign * tri.point(vh)[0] > sign * tri.point(TriMesh::VertexHandle(best))[0]) best = vh.idx();
  }
  return best;
}

// Sized answers: a region of the painted share on every mesh that has the painted labels, the
// mirror partner included, where the paper's q < 1 finds nothing.
TEST(SelectQuery, SizedAnswerCoversThePaintedShareAndItsMirrorPartner) {
  semantic::DatabaseOptions opt;
  opt.method = geodesic::Method::Heat;
  opt.cache_dir = test::temp_dir("select_sized_cache");
  semantic::Database db;
  db.add(std::make_shared<Mesh>(two_arms(4)), opt);
  db.add(std::make_shared<Mesh>(two_arms(3, 1.6)), opt);  // other proportions, other resolution
  const QueryIndex index(db);
  const Mesh& source = *db.entries()[0].mesh;
  const Mesh& target = *db.entries()[1].mesh;
  // A small disk at the tip of the +x arm.
  const int tip = extreme_x(source, 1.0);
  SurfacePoint c;
  c.face = (*source.tri().vf_range(TriMesh::VertexHandle(tip)).begin()).idx();
  const std::vector<int> disk = brush_disk(source, c, 0.3);
  ASSERT_GT(disk.size(), 5u);
  const Painted painted = painted_region(source, index.descriptor(0), disk);
  EXPECT_NEAR(painted.share, area_of(disk, index.vertex_areas(0)) / surface_area(source), 1e-9);
  ASSERT_EQ(painted.labels.size(), 1u);
  EXPECT_EQ(db.label_space()[painted.labels[0]], "arm");

  const Ellipsoid e = fit_ellipsoid(source, index.descriptor(0), disk);
  const auto results = index.query(e, painted, AnswerOptions{});
  ASSERT_EQ(results.size(), 2u);
  const MeshResult& r = results[1];
  ASSERT_FALSE(r.rejected);
  // Two regions, one at each arm's tip, each of about the painted share of the target.
  ASSERT_EQ(r.regions.size(), 2u);
  const double total = surface_area(target);
  std::set<int> sides;
  for (const Region& g : r.regions) {
    EXPECT_NEAR(g.area / total, painted.share, 0.5 * painted.share) << g.vertices.size();
    const TriMesh& tri = target.tri();
    double x = 0.0;
    for (int v : g.vertices) x += tri.point(TriMesh::VertexHandle(v))[0];
    x /= static_cast<double>(g.vertices.size());
    EXPECT_GT(std::abs(x), 1.2) << "a region away from the arm tips";  // the tips are at |x| = 1.6
    sides.insert(x > 0 ? 1 : -1);
    for (int end : {extreme_x(target, 1.0), extreme_x(target, -1.0)}) {
      if ((x > 0) == (target.tri().point(TriMesh::VertexHandle(end))[0] > 0)) {
        EXPECT_TRUE(std::binary_search(g.vertices.begin(), g.vertices.end(), end)) << "the tip itself";
      }
    }
  }
  EXPECT_EQ(sides.size(), 2u);
  // Both tips painted: two pieces, each answer region sized like one of them.
  std::vector<int> both = disk;
  SurfacePoint c2;
  c2.face = (*source.tri().vf_range(TriMesh::VertexHandle(extreme_x(source, -1.0))).begin()).idx();
  for (int v : brush_disk(source, c2, 0.3)) both.push_back(v);
  std::sort(both.begin(), both.end());
  const Painted two = painted_region(source, index.descriptor(0), both);
  EXPECT_EQ(two.pieces, 2);
  const auto pair = index.query_one(fit_ellipsoid(source, index.descriptor(0), both), 1, two, AnswerOptions{});
  ASSERT_EQ(pair.regions.size(), 2u);
  for (const Region& g : pair.regions) EXPECT_NEAR(g.area / total, two.share / 2, 0.25 * two.share);
  // Half the scale: precise answers half as large.
  AnswerOptions precise;
  precise.scale = 0.5;
  const auto small = index.query_entry(e, 1, painted, precise);
  EXPECT_NEAR(area_of(small, index.vertex_areas(1)), 0.5 * area_of(r.selected, index.vertex_areas(1)),
              0.25 * area_of(r.selected, index.vertex_areas(1)));
  // An ellipsoid moved away from every descriptor: the paper's q < 1 retrieves nothing, the sized
  // answer still the closest places.
  Ellipsoid moved = e;
  for (int i = 0; i < moved.dims(); ++i) moved.center[i] += 2.0;
  EXPECT_TRUE(index.query_entry(moved, 1).empty());
  EXPECT_FALSE(index.query_entry(moved, 1, painted, AnswerOptions{}).empty());
  // The whole mesh painted: the whole target retrieved.
  std::vector<int> all(static_cast<std::size_t>(source.num_vertices()));
  for (int v = 0; v < source.num_vertices(); ++v) all[static_cast<std::size_t>(v)] = v;
  const Painted everything = painted_region(source, index.descriptor(0), all);
  EXPECT_NEAR(everything.share, 1.0, 1e-12);
  EXPECT_EQ(index.query_entry(hypersphere(index.descriptor(0), all), 1, everything, AnswerOptions{}).size(),
            static_cast<std::size_t>(target.num_vertices()));
  // One vertex painted: one vertex retrieved per occurrence at most.
  const Painted one = painted_region(source, index.descriptor(0), {tip});
  const auto point = index.query_entry(hypersphere(index.descriptor(0), {tip}), 1, one, AnswerOptions{});
  EXPECT_GE(point.size(), 1u);
  EXPECT_LE(point.size(), 2u);
}

// Whole parts painted ask for those parts: the answer on a mesh of other proportions is its own
// arms, all of them, not a region of the painted share.
TEST(SelectQuery, WholePartsPaintedRetrieveTheSameLabelsWhateverTheirShare) {
  semantic::DatabaseOptions opt;
  opt.method = geodesic::Method::Heat;
  opt.cache_dir = test::temp_dir("select_whole_cache");
  semantic::Database db;
  db.add(std::make_shared<Mesh>(two_arms(4)), opt);
  db.add(std::make_shared<Mesh>(two_arms(3, 1.6)), opt);
  const QueryIndex index(db);
  const Mesh& source = *db.entries()[0].mesh;
  const Mesh& target = *db.entries()[1].mesh;
  const std::vector<int> arms = source.label_vertices(source.labels().find("arm"));
  const Painted whole = painted_region(source, index.descriptor(0), arms);
  EXPECT_TRUE(whole.whole_labels);
  const auto r = index.query_one(fit_ellipsoid(source, index.descriptor(0), arms), 1, whole, AnswerOptions{});
  std::vector<int> truth = target.label_vertices(target.labels().find("arm"));
  EXPECT_EQ(r.selected, truth);
  EXPECT_EQ(r.regions.size(), 2u);
  // The same painting sized by its share (as a painted disk is) gives another answer: the whole
  // parts are what made it exact.
  Painted as_share = whole;
  as_share.whole_labels = false;
  const auto sized = index.query_one(fit_ellipsoid(source, index.descriptor(0), arms), 1, as_share, AnswerOptions{});
  EXPECT_NE(sized.selected, truth);
  // Half an arm is not a whole part: sized as before.
  std::vector<int> half;
  for (int v : arms) {
    if (source.tri().point(TriMesh::VertexHandle(v))[0] > 0) half.push_back(v);
  }
  const Painted part = painted_region(source, index.descriptor(0), half);
  EXPECT_FALSE(part.whole_labels);
}

// A sphere of radius `scale` with a small cap (a tenth of its area) and the rest.
Mesh small_cap(int sub, double scale) {
  Surface s = test::icosphere(sub);
  for (auto& p : s.vertices) p *= scale;
  Mesh m = Mesh::from_surface(s, "small_cap");
  Labels l;
  l.names = {"cap", "rest"};
  for (const Tri& t : s.faces) {
    const double z = (s.vertices[t[0]].z() + s.vertices[t[1]].z() + s.vertices[t[2]].z()) / (3 * scale);
    l.face.push_back(z > 0.8 ? 0 : 1);
  }
  m.set_labels(l);
  return m;
}

// The two ends of what can be painted. The whole mesh: every mesh answers with all of itself,
// though the cap holds too little of the painting to count as a label it lies on. One vertex, on
// a mesh whose areas are below 1 (PSB's scale): a small place around the same point, not a whole
// label (its vertex count was once compared with the labels' areas, and a single vertex retrieved
// whole labels).
TEST(SelectQuery, WholeMeshAndOneVertexPaintedGetSensibleAnswers) {
  semantic::DatabaseOptions opt;
  opt.method = geodesic::Method::Heat;
  opt.cache_dir = test::temp_dir("select_ends_cache");
  semantic::Database db;
  db.add(std::make_shared<Mesh>(small_cap(3, 0.1)), opt);
  db.add(std::make_shared<Mesh>(small_cap(4, 0.12)), opt);
  const QueryIndex index(db);
  const Mesh& source = *db.entries()[0].mesh;
  const Mesh& target = *db.entries()[1].mesh;
  std::vector<int> all(static_cast<std::size_t>(source.num_vertices()));
  for (int v = 0; v < source.num_vertices(); ++v) all[static_cast<std::size_t>(v)] = v;
  const Painted whole = painted_region(source, index.descriptor(0), all);
  EXPECT_EQ(whole.labels.size(), 1u);  // the cap is a tenth of the painting
  EXPECT_TRUE(whole.whole_labels);
  EXPECT_EQ(whole.whole.size(), 2u);
  const auto r = index.query_one(fit_ellipsoid(source, index.descriptor(0), all), 1, whole, AnswerOptions{});
  EXPECT_EQ(static_cast<int>(r.selected.size()), target.num_vertices());

  const int top = [&] {
    int best = 0;
    for (auto vh : source.tri().vertices()) {
      if (source.tri().point(vh)[2] > source.tri().point(TriMesh::VertexHandle(best))[2]) best = vh.idx();
    }
    return best;
  }();
  const Painted one = painted_region(source, index.descriptor(0), {top});
  EXPECT_FALSE(one.whole_labels);
  EXPECT_TRUE(one.whole.empty());
  const auto r1 = index.query_one(fit_ellipsoid(source, index.descriptor(0), {top}), 1, one, AnswerOptions{});
  ASSERT_FALSE(r1.selected.empty());
  const std::vector<double> area = vertex_areas(target);
  double total = 0.0;
  for (double a : area) total += a;
  EXPECT_LT(area_of(r1.selected, area), 0.02 * total);
  for (int v : r1.selected) EXPECT_GT(target.tri().point(TriMesh::VertexHandle(v))[2], 0.9 * 0.12) << v;
}

// A mesh that has none of the labels the painted region lies on retrieves nothing (a tail
// painted on a four-legged animal, queried on one without a tail), even with sized answers.
TEST(SelectQuery, SizedAnswerIsEmptyWhereTheMeaningIsAbsent) {
  semantic::DatabaseOptions opt;
  opt.method = geodesic::Method::Heat;
  opt.cache_dir = test::temp_dir("select_absent_meaning_cache");
  semantic::Database db;
  db.add(std::make_shared<Mesh>(banded(3)), opt);
  Mesh capless = banded(3, 1.2);
  Labels l = capless.labels();
  for (int& f : l.face) f = f == 0 ? 1 : f;  // the cap becomes "upper"
  capless.set_labels(l);
  db.add(std::make_shared<Mesh>(capless), opt);
  const QueryIndex index(db);
  const Mesh& source = *db.entries()[0].mesh;
  const auto cap = vertices_with_label(source, "cap");
  const Painted painted = painted_region(source, index.descriptor(0), cap);
  ASSERT_EQ(painted.labels.size(), 1u);  // the cap's rim alone does not put it on "upper"
  const Ellipsoid e = fit_ellipsoid(source, index.descriptor(0), cap);
  const auto results = index.query(e, painted, AnswerOptions{});
  EXPECT_FALSE(results[0].rejected);
  EXPECT_TRUE(results[1].rejected);
  EXPECT_TRUE(results[1].selected.empty());
  // A region on "upper" is found on both.
  const auto upper = vertices_with_label(source, "upper");
  const Painted on_upper = painted_region(source, index.descriptor(0), upper);
  EXPECT_FALSE(
      index.query_entry(fit_ellipsoid(source, index.descriptor(0), upper), 1, on_upper, AnswerOptions{}).empty());
}

// Landmarks from labels alone, on the two-armed sphere: a tip per arm (each other's partner),
// the loops where the arms meet the body, points along the arms; none on the two-looped body
// whose ends have the same name.
TEST(SelectLandmarks, TipsLoopsAndPointsAlongEachPart) {
  const Mesh m = two_arms(4, 1.5);
  std::map<std::string, std::vector<int>> found;
  for (const auto& l : find_landmarks(m)) found[l.name] = l.vertices;
  ASSERT_TRUE(found.count("tip:arm"));
  ASSERT_EQ(found["tip:arm"].size(), 2u);
  const TriMesh& tri = m.tri();
  auto x = [&](int v) { return tri.point(TriMesh::VertexHandle(v))[0]; };
  // The tips are the ends of the arms, one on each side.
  EXPECT_GT(std::abs(x(found["tip:arm"][0])), 1.45);
  EXPECT_GT(std::abs(x(found["tip:arm"][1])), 1.45);
  EXPECT_LT(x(found["tip:arm"][0]) * x(found["tip:arm"][1]), 0.0);
  ASSERT_TRUE(found.count("loop:arm>body"));
  for (int v : found["loop:arm>body"]) EXPECT_NEAR(std::abs(x(v)), 0.75, 0.15);  // the border at |x| = 0.5 * 1.5
  ASSERT_TRUE(found.count("along:arm:1/3"));
  ASSERT_TRUE(found.count("along:arm:2/3"));
  for (int k = 0; k < 2; ++k) {
    const double a = std::abs(x(found["along:arm:1/3"][k])), b = std::abs(x(found["along:arm:2/3"][k]));
    EXPECT_GT(a, 0.75);
    EXPECT_GT(b, a);
    EXPECT_LT(b, 1.5);
  }
  EXPECT_EQ(found.size(), 4u);  // nothing on the body: both its loops lead to "arm"
  // A disk of a given area around both tips: each grows on its own.
  const auto area = vertex_areas(m);
  const auto both = grow_by_area(m, area, found["tip:arm"], 0.05 * surface_area(m), true);
  EXPECT_NEAR(area_of(both, area), 0.1 * surface_area(m), 0.02 * surface_area(m));
}

// The landmark protocol on real meshes: sized answers never come back empty on a mesh with the
// landmark's part, and they beat the paper's q < 1 answer at every radius.
TEST(SelectEvaluate, SizedAnswersBeatTheEllipsoidOnPsbHumanLandmarks) {
  const auto psb = test::psb_dir();
  if (psb.empty()) GTEST_SKIP() << "../shared/data/psb is absent";
  semantic::DatabaseOptions opt;
  opt.method = geodesic::Method::Heat;
  opt.cache_dir = test::temp_dir("select_eval_cache");
  const auto all = semantic::Database::open(psb / "Human", opt);
  // Six of the humans (30 ordered pairs) keep the test cheap under the sanitizers.
  semantic::Database db;
  for (const auto& e : all.entries()) {
    if (e.labeled() && db.num_labeled() < 6) db.add(e.mesh, opt);
  }
  const QueryIndex index(db);
  std::vector<std::string> group(db.entries().size(), "Human");
  const std::vector<Retriever> balanced{{"balanced", false, Energy::Balanced, false, {}}};
  ScoreTable sized, paper;
  const std::vector<double> radii{0.05, 0.2};
  evaluate_landmark_retrieval(index, group, balanced, FitOptions{}, AnswerOptions{}, radii, sized);
  evaluate_landmark_retrieval(index, group, balanced, FitOptions{}, AnswerOptions{Extent::Ellipsoid}, radii, paper);
  for (double r : radii) {
    const std::string k = radius_key(r);
    auto& s = sized["balanced"]["Human"];
    auto& p = paper["balanced"]["Human"];
    std::printf("PSB Human landmarks %s: IoU %.3f (q<1: %.3f), hit %.3f (%.3f), empty %.3f (%.3f), %d cases\n",
                k.c_str(), s[k].mean(), p[k].mean(), s[k + "/hit"].mean(), p[k + "/hit"].mean(), s[k + "/empty"].mean(),
                p[k + "/empty"].mean(), s[k].count);
    EXPECT_GT(s[k].count, 400);
    EXPECT_EQ(s[k + "/empty"].mean(), 0.0);
    EXPECT_GT(s[k].mean(), p[k].mean());
  }
}

}  // namespace
}  // namespace graft::select
