#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iterator>
#include <limits>

#include "core/mesh/io.hpp"
#include "core/mesh/topology.hpp"
#include "core/select/brush.hpp"
#include "core/select/placement.hpp"
#include "core/select/query.hpp"
#include "tests/support/test_support.hpp"

namespace graft::select {
namespace {

// A stretched sphere labeled by the nearest of four tetrahedral directions (no two label
// centroids on a line), moved by `motion` (a rotation or a reflection, a scale, a translation).
Mesh placement_blob(const Eigen::Matrix3d& motion, const Eigen::Vector3d& shift) {
  Surface s = test::icosphere(3);
  const Eigen::Vector3d dirs[4] = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
  Labels l;
  l.names = {"a", "b", "c", "d"};
  for (auto& p : s.vertices) p = Vec3(1.6 * p.x(), p.y(), 0.7 * p.z());
  for (const Tri& t : s.faces) {
    const Vec3 c = (s.vertices[t[0]] + s.vertices[t[1]] + s.vertices[t[2]]) / 3.0;
    int best = 0;
    for (int i = 1; i < 4; ++i) best = c.dot(dirs[i]) > c.dot(dirs[best]) ? i : best;
    l.face.push_back(best);
  }
  for (auto& p : s.vertices) p = motion * p + shift;
  Mesh m = Mesh::from_surface(s, "blob");
  m.set_labels(l);
  return m;
}

TEST(SelectPlacement, ThePaintedPlaceMapsOntoAMovedReflectedCopy) {
  semantic::DatabaseOptions opt;
  opt.method = geodesic::Method::Heat;
  opt.cache_dir = test::temp_dir("select_placement_cache");
  semantic::Database db;
  db.add(std::make_shared<Mesh>(placement_blob(Eigen::Matrix3d::Identity(), Eigen::Vector3d::Zero())), opt);
  const Eigen::Matrix3d turn = Eigen::AngleAxisd(0.9, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Eigen::Matrix3d mirror = Eigen::Vector3d(-1, 1, 1).asDiagonal();
  db.add(std::make_shared<Mesh>(placement_blob(2.5 * turn * mirror, Eigen::Vector3d(3, -1, 7))), opt);
  const QueryIndex index(db);
  const Mesh& source = *db.entries()[0].mesh;
  const Mesh& target = *db.entries()[1].mesh;
  const int labels = static_cast<int>(db.label_space().size());
  Eigen::MatrixX3d x;
  const PlacementFrame frame = placement_frame(target, index.descriptor(1), labels, &x);
  for (int at : {0, source.num_vertices() / 3, source.num_vertices() / 2}) {
    SurfacePoint c;
    const auto fh = *source.tri().vf_range(TriMesh::VertexHandle(at)).begin();
    c.face = fh.idx();
    int corner = 0;
    for (auto vh : source.tri().fv_range(fh)) c.bary[corner++] = vh.idx() == at ? 1.0 : 0.0;
    const std::vector<int> disk = brush_disk(source, c, 0.4);
    ASSERT_GT(disk.size(), 3u);
    const Painted painted = painted_region(source, index.descriptor(0), disk, true);
    ASSERT_TRUE(painted.placement.valid);
    for (PlacementFrom from : {PlacementFrom::Mesh, PlacementFrom::Part}) {
      const auto mapped = map_placement(painted.placement, frame, from);
      ASSERT_EQ(mapped.size(), 1u) << "one part per label: no left-right pairs, one alignment";
      // The copy's vertex nearest the mapped point is the painted centroid's own copy (the
      // copy keeps the vertex order), up to the disk's size.
      int nearest = -1;
      double best = std::numeric_limits<double>::infinity();
      for (int v = 0; v < target.num_vertices(); ++v) {
        const double d = (x.row(v).transpose() - mapped[0]).squaredNorm();
        if (d < best) {
          best = d;
          nearest = v;
        }
      }
      Eigen::MatrixX3d xs;
      placement_frame(source, index.descriptor(0), labels, &xs);
      EXPECT_LT((xs.row(nearest).transpose() - painted.placement.at).norm(), 0.5 * painted.placement.radius)
          << to_string(from) << " from vertex " << at;
    }
    // With the prior on, the answer on the copy holds the painted vertex's copy.
    AnswerOptions prior;
    prior.placement_weight = 1.0;
    const Ellipsoid e = fit_ellipsoid(source, index.descriptor(0), disk);
    const auto answer = index.query_entry(e, 1, painted, prior);
    EXPECT_TRUE(std::binary_search(answer.begin(), answer.end(), at)) << at;
  }
}

TEST(SelectPlacement, TooFewSharedLabelsMeanNoPrior) {
  PaintedPlacement painted;
  painted.valid = true;
  painted.frame.label.resize(4);
  painted.frame.parts.resize(4);
  PlacementFrame target = painted.frame;
  for (int l = 0; l < 2; ++l) {
    painted.frame.label[static_cast<std::size_t>(l)] = {Eigen::Vector3d(l, 0, 0), 0.5};
    target.label[static_cast<std::size_t>(l)] = {Eigen::Vector3d(0, l, 0), 0.5};
  }
  EXPECT_TRUE(map_placement(painted, target, PlacementFrom::Mesh).empty());
  // Three shared labels on a line leave a rotation about it free: no prior either.
  painted.frame.label[2] = {Eigen::Vector3d(2, 0, 0), 0.5};
  target.label[2] = {Eigen::Vector3d(0, 2, 0), 0.5};
  EXPECT_TRUE(map_placement(painted, target, PlacementFrom::Mesh).empty());
  painted.frame.label[3] = {Eigen::Vector3d(0, 1, 0), 0.5};
  target.label[3] = {Eigen::Vector3d(-1, 0, 0), 0.5};
  EXPECT_EQ(map_placement(painted, target, PlacementFrom::Mesh).size(), 1u);
}

// The chest and the back of a human, told apart by the mesh's own landmarks, independently of
// the placement frame: up from the feet to the head, front from the ankles to the feet (toes
// point forward), levels measured from the torso's centroid towards the neck (the head's border).
struct HumanAxes {
  Eigen::Vector3d up, front, torso, neck;
};

Eigen::Vector3d placement_test_point(const Mesh& m, int v) {
  const auto& p = m.tri().point(TriMesh::VertexHandle(v));
  return {p[0], p[1], p[2]};
}

Eigen::Vector3d placement_test_mean(const Mesh& m, const std::vector<int>& vs) {
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int v : vs) c += placement_test_point(m, v);
  return c / std::max<double>(1.0, static_cast<double>(vs.size()));
}

std::vector<int> placement_test_label(const Mesh& m, const char* name) {
  const int k = m.labels().find(name);
  return k == Labels::kNone ? std::vector<int>{} : m.label_vertices(k);
}

HumanAxes human_axes(const Mesh& m) {
  const std::vector<int> foot = placement_test_label(m, "foot"), leg = placement_test_label(m, "lowerleg");
  const std::vector<int> head = placement_test_label(m, "head"), torso = placement_test_label(m, "torso");
  std::vector<int> ankle, neck;
  std::set_intersection(foot.begin(), foot.end(), leg.begin(), leg.end(), std::back_inserter(ankle));
  std::set_intersection(head.begin(), head.end(), torso.begin(), torso.end(), std::back_inserter(neck));
  HumanAxes a;
  a.up = (placement_test_mean(m, head) - placement_test_mean(m, foot)).normalized();
  const Eigen::Vector3d toes = placement_test_mean(m, foot) - placement_test_mean(m, ankle);
  a.front = (toes - toes.dot(a.up) * a.up).normalized();
  a.torso = placement_test_mean(m, torso);
  a.neck = placement_test_mean(m, neck);
  return a;
}

// Where `at` lies between the back (0) and the front (1) of the torso, at its own level: among
// the torso's vertices within a tenth of the centroid-to-neck height of that level.
double front_of_torso(const Mesh& m, const HumanAxes& a, const Eigen::Vector3d& at) {
  const double slab = 0.1 * (a.neck - a.torso).dot(a.up);
  const double level = (at - a.torso).dot(a.up);
  double back = std::numeric_limits<double>::infinity(), front = -back;
  for (int v : placement_test_label(m, "torso")) {
    const Eigen::Vector3d y = placement_test_point(m, v) - a.torso;
    if (std::abs(y.dot(a.up) - level) > slab) continue;
    back = std::min(back, y.dot(a.front));
    front = std::max(front, y.dot(a.front));
  }
  return ((at - a.torso).dot(a.front) - back) / std::max(front - back, 1e-12);
}

// A disk on the chest of one PSB human (its torso's front-most vertex half-way up from the
// torso's centroid to the neck, radius 0.08 of the bounding diagonal) queried on the nine other
// humans: with the placement prior (the default) the deepest answer region's area centroid lies
// off the back quarter of the torso on every one of them. The label distances alone see the chest
// and the back alike: without the prior (measured when this was written) the answers on 11 and 19
// lie on the back (0.13 and 0.14 of the way from back to front; 0.90 and 0.79 with the prior),
// 4 of 9 on the back half (1 of 9 with the prior: 9, the side below the armpit, 0.37).
TEST(SelectPlacement, AChestDiskRetrievesTheChestNotTheBackOnOtherPsbHumans) {
  const fs::path psb = test::psb_dir();
  if (psb.empty()) GTEST_SKIP() << "no PSB data in ../shared";
  semantic::DatabaseOptions opt;
  opt.method = geodesic::Method::Heat;
  opt.cache_dir = test::temp_dir("select_placement_psb_cache");
  semantic::Database db;
  for (const char* name : {"1", "3", "5", "7", "9", "11", "13", "15", "17", "19"}) {
    db.add(std::make_shared<Mesh>(load_mesh(psb / "Human" / (std::string(name) + ".off"))), opt);
  }
  const QueryIndex index(db);
  const Mesh& source = *db.entries()[0].mesh;
  const HumanAxes sa = human_axes(source);
  int chest = -1;
  double most = -std::numeric_limits<double>::infinity();
  for (int v : placement_test_label(source, "torso")) {
    const Eigen::Vector3d x = placement_test_point(source, v) - sa.torso;
    const double level = x.dot(sa.up) / std::max((sa.neck - sa.torso).dot(sa.up), 1e-12);
    if (level < 0.35 || level > 0.65 || x.dot(sa.front) <= most) continue;
    most = x.dot(sa.front);
    chest = v;
  }
  ASSERT_GE(chest, 0);
  EXPECT_GT(front_of_torso(source, sa, placement_test_point(source, chest)), 0.99);
  SurfacePoint c;
  const auto fh = *source.tri().vf_range(TriMesh::VertexHandle(chest)).begin();
  c.face = fh.idx();
  int corner = 0;
  for (auto vh : source.tri().fv_range(fh)) c.bary[corner++] = vh.idx() == chest ? 1.0 : 0.0;
  Eigen::Vector3d lo = placement_test_point(source, 0), hi = lo;
  for (int v = 0; v < source.num_vertices(); ++v) {
    lo = lo.cwiseMin(placement_test_point(source, v));
    hi = hi.cwiseMax(placement_test_point(source, v));
  }
  const std::vector<int> disk = brush_disk(source, c, 0.08 * (hi - lo).norm());
  const Ellipsoid e = fit_ellipsoid(source, index.descriptor(0), disk);
  const Painted painted = painted_region(source, index.descriptor(0), disk, true);
  ASSERT_TRUE(painted.placement.valid);
  const AnswerOptions o;  // the default: with the prior
  ASSERT_GT(o.placement_weight, 0.0);
  for (const auto& r : index.query(e, painted, o)) {
    if (r.entry == 0) continue;
    const Mesh& target = *db.entries()[static_cast<std::size_t>(r.entry)].mesh;
    ASSERT_FALSE(r.regions.empty()) << target.origin;
    EXPECT_TRUE(r.placement) << target.origin;
    // The deepest region: the one the ranked list puts first among regions of the same size.
    const auto best = std::min_element(r.regions.begin(), r.regions.end(),
                                       [](const Region& a, const Region& b) { return a.mean_q < b.mean_q; });
    const std::vector<double> area = vertex_areas(target);
    Eigen::Vector3d at = Eigen::Vector3d::Zero();
    double total = 0.0;
    for (int v : best->vertices) {
      at += area[static_cast<std::size_t>(v)] * placement_test_point(target, v);
      total += area[static_cast<std::size_t>(v)];
    }
    EXPECT_GT(front_of_torso(target, human_axes(target), at / total), 0.25)
        << target.origin << ": the chest's answer lies on the back";
  }
}

// Bipeds and quadrupeds share two labels, too few for a frame, so the prior places no answer of one
// family for a painting on the other. Mean q ranks answers across meshes; an unplaced answer must
// not outrank the placed ones by the whole prior term: a biped's painted head lists the other
// bipeds' heads first (without the unplaced term, every quadruped came first).
TEST(SelectPlacement, AnswersThePriorCannotPlaceDoNotOutrankPlacedOnes) {
  namespace fs = std::filesystem;
  if (!test::have_default_db()) GTEST_SKIP() << "no default database";
  semantic::DatabaseOptions opt;
  opt.method = geodesic::Method::Heat;
  opt.cache_dir = test::temp_dir("select_placement_unplaced_cache");
  const auto db = semantic::Database::open(fs::path(GRAFT_DEFAULT_DB), opt);
  const QueryIndex index(db);
  int s = -1;
  for (std::size_t i = 0; i < db.entries().size(); ++i)
    if (db.entries()[i].path.stem() == "biped_00_lo") s = static_cast<int>(i);
  ASSERT_GE(s, 0);
  const Mesh& source = *db.entries()[static_cast<std::size_t>(s)].mesh;
  int top = -1;  // the head's highest vertex
  for (int v : placement_test_label(source, "head"))
    if (top < 0 || source.tri().point(TriMesh::VertexHandle(v))[1] > source.tri().point(TriMesh::VertexHandle(top))[1])
      top = v;
  ASSERT_GE(top, 0);
  SurfacePoint c;
  const auto fh = *source.tri().vf_range(TriMesh::VertexHandle(top)).begin();
  c.face = fh.idx();
  int corner = 0;
  for (auto vh : source.tri().fv_range(fh)) c.bary[corner++] = vh.idx() == top ? 1.0 : 0.0;
  const std::vector<int> disk = brush_disk(source, c, 0.08 * bounding_diagonal(source));
  const Ellipsoid e = fit_ellipsoid(source, index.descriptor(s), disk);
  const Painted painted = painted_region(source, index.descriptor(s), disk, true);
  ASSERT_TRUE(painted.placement.valid);
  const AnswerOptions o;
  const double unplaced = unplaced_rank_term(painted.placement, o.placement_weight, o.placement_floor, o.placement_cap);
  EXPECT_GT(unplaced, 0.0);
  const auto results = index.query(e, painted, o);
  auto family = [&](int entry) { return db.entries()[static_cast<std::size_t>(entry)].path.parent_path().filename(); };
  int placed = 0, unplaced_meshes = 0;
  for (const MeshResult& r : results) {
    if (r.entry == s || r.rejected) continue;
    EXPECT_EQ(r.placement, family(r.entry) == "biped") << db.entries()[static_cast<std::size_t>(r.entry)].path;
    (r.placement ? placed : unplaced_meshes) += 1;
    if (!r.placement) {
      for (const Region& g : r.regions) {
        EXPECT_GE(g.mean_q, unplaced);
      }
    }
  }
  EXPECT_GT(placed, 0);
  EXPECT_GT(unplaced_meshes, 0);
  const auto hits = rank_hits(results, index, painted.share, s);
  ASSERT_FALSE(hits.empty());
  EXPECT_EQ(family(hits.front().entry), "biped") << db.entries()[static_cast<std::size_t>(hits.front().entry)].path;
}
}  // namespace
}  // namespace graft::select
