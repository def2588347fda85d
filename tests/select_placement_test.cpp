#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <limits>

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

}  // namespace
}  // namespace graft::select
