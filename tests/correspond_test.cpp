// core/correspond: the LAP against brute force, LLE weights, the input graph, the refinement,
// the model file, a tiny network that must learn a toy correspondence, and the same path at a
// size the sanitizer run can afford.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <set>

#include "core/correspond/assignment.hpp"
#include "core/correspond/correspond.hpp"
#include "core/correspond/graph.hpp"
#include "core/correspond/model.hpp"
#include "core/correspond/network.hpp"
#include "core/util/error.hpp"
#include "tests/support/test_support.hpp"

namespace graft {
namespace {

namespace cr = graft::correspond;
namespace fs = std::filesystem;

// The optimum by enumeration: every row takes an allowed unused column or stays unassigned.
double brute_force_lap(const cr::SparseCosts& p, double unassigned) {
  std::vector<char> used(p.columns, 0);
  std::function<double(int)> best = [&](int r) -> double {
    if (r == p.rows) return 0.0;
    double b = unassigned + best(r + 1);
    for (int e = p.first[r]; e < p.first[r + 1]; ++e) {
      const int j = p.column[e];
      if (used[j]) continue;
      used[j] = 1;
      b = std::min(b, p.cost[e] + best(r + 1));
      used[j] = 0;
    }
    return b;
  };
  return best(0);
}

TEST(CorrespondLap, MatchesBruteForceOnSmallRandomInstances) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  int with_unassigned = 0, with_augmentations = 0;
  for (int trial = 0; trial < 400; ++trial) {
    cr::SparseCosts p;
    p.rows = 1 + static_cast<int>(rng() % 7);
    p.columns = 1 + static_cast<int>(rng() % 8);
    const double density = 0.3 + 0.7 * u01(rng);
    for (int r = 0; r < p.rows; ++r) {
      for (int j = 0; j < p.columns; ++j)
        if (u01(rng) < density) {
          p.column.push_back(j);
          // Few distinct values half the time, so ties are exercised too.
          p.cost.push_back(trial % 2 ? std::round(u01(rng) * 3) : u01(rng));
        }
      p.first.push_back(static_cast<int>(p.column.size()));
    }
    const double unassigned = 0.5 + u01(rng);
    const cr::LapSolution s = cr::solve_sparse_lap(p, unassigned);
    ASSERT_NEAR(s.cost, brute_force_lap(p, unassigned), 1e-9) << "trial " << trial;
    // The solution is feasible: allowed columns, none twice.
    std::set<int> seen;
    for (int r = 0; r < p.rows; ++r) {
      const int j = s.column[r];
      if (j < 0) continue;
      EXPECT_TRUE(seen.insert(j).second);
      bool allowed = false;
      for (int e = p.first[r]; e < p.first[r + 1]; ++e) allowed = allowed || p.column[e] == j;
      EXPECT_TRUE(allowed);
    }
    with_unassigned += s.unassigned > 0;
    with_augmentations += s.augmentations > 0;
  }
  // The instances reach both the private "unassigned" columns and the augmenting paths.
  EXPECT_GT(with_unassigned, 20);
  EXPECT_GT(with_augmentations, 100);
}

TEST(CorrespondLap, CandidatesWithConflictsBecomeABijection) {
  // 50 vertices whose argmax all collide in pairs; the second candidate is the right one for half.
  const int n = 50;
  cr::Candidates c;
  c.rows = n;
  c.k = 2;
  for (int i = 0; i < n; ++i) {
    const int first = i - i % 2;  // rows 2t and 2t+1 both prefer column 2t
    c.column.push_back(first);
    c.prob.push_back(i % 2 ? 0.6f : 0.5f);
    c.column.push_back(i % 2 ? i - 1 : i + 1);
    c.prob.push_back(0.3f);
  }
  const std::vector<int> argmax = cr::argmax_assignment(c);
  EXPECT_EQ(std::set<int>(argmax.begin(), argmax.end()).size(), 25u);
  const cr::LapAssignment lap = cr::lap_assignment(c, n);
  EXPECT_EQ(std::set<int>(lap.map.begin(), lap.map.end()).size(), static_cast<std::size_t>(n));
  EXPECT_EQ(lap.kept_argmax, 0);
  // Total 0.6 + 0.3 beats 0.5 + 0.3: the odd row keeps the shared column.
  for (int t = 0; t < n / 2; ++t) {
    EXPECT_EQ(lap.map[2 * static_cast<std::size_t>(t) + 1], 2 * t);
    EXPECT_EQ(lap.map[2 * static_cast<std::size_t>(t)], 2 * t + 1);
  }
}

TEST(CorrespondGraph, NearestAlongSurfaceAreCloseDistinctNeighbours) {
  const Surface s = test::icosphere(3);
  const cr::Neighbourhoods nb = cr::nearest_along_surface(s, 6);
  ASSERT_EQ(nb.rows, s.num_vertices());
  double edge = 0;
  for (const Tri& t : s.faces) edge = std::max(edge, (s.vertices[t[0]] - s.vertices[t[1]]).norm());
  for (int v = 0; v < nb.rows; ++v) {
    std::set<int> row(nb.row(v), nb.row(v) + 6);
    EXPECT_EQ(row.size(), 6u);
    EXPECT_EQ(row.count(v), 0u);
    for (int w : row) EXPECT_LE((s.vertices[w] - s.vertices[v]).norm(), 2 * edge + 1e-12);
  }
}

TEST(CorrespondGraph, LleWeightsReconstructPlanarNeighbourhoodsAndSumToOne) {
  // On a plane, a vertex is an affine combination of its neighbours: the error is the
  // regularization's only.
  Surface s;
  const int n = 12;
  for (int y = 0; y <= n; ++y)
    for (int x = 0; x <= n; ++x) s.vertices.emplace_back(x + 0.3 * std::sin(7.0 * y), y + 0.2 * std::cos(5.0 * x), 0.0);
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const int a = y * (n + 1) + x;
      s.faces.push_back({a, a + 1, a + n + 2});
      s.faces.push_back({a, a + n + 2, a + n + 1});
    }
  const cr::Neighbourhoods nb = cr::nearest_along_surface(s, 6);
  const std::vector<float> w = cr::lle_weights(s.vertices, nb, 1e-6);
  double worst = 0;
  for (int v = 0; v < nb.rows; ++v) {
    Vec3 rec = Vec3::Zero();
    double sum = 0;
    for (int j = 0; j < 6; ++j) {
      rec += w[v * 6 + j] * s.vertices[nb.row(v)[j]];
      sum += w[v * 6 + j];
    }
    EXPECT_NEAR(sum, 1.0, 1e-5);
    worst = std::max(worst, (rec - s.vertices[v]).norm());
  }
  EXPECT_LT(worst, 1e-3);  // grid step 1
}

TEST(CorrespondRefine, ReplacesIsolatedOutliersByTheirNearestInlier) {
  const Surface s = test::icosphere(3);  // source = reference, the identity map
  const cr::Neighbourhoods nb = cr::nearest_along_surface(s, 6);
  std::vector<int> map(s.num_vertices());
  for (int v = 0; v < s.num_vertices(); ++v) map[v] = v;
  // Three vertices thrown to the antipode (as a symmetric flip would).
  const std::vector<int> broken{5, 77, 200};
  auto antipode = [&](int v) {
    int best = 0;
    for (int w = 0; w < s.num_vertices(); ++w)
      if ((s.vertices[w] + s.vertices[v]).norm() < (s.vertices[best] + s.vertices[v]).norm()) best = w;
    return best;
  };
  for (int v : broken) map[v] = antipode(v);
  const cr::Refinement r = cr::refine_outliers(s, nb, map, s.vertices, cr::surface_area(s));
  EXPECT_EQ(r.outliers, 3);
  for (int v : broken) EXPECT_LT((s.vertices[r.map[v]] - s.vertices[v]).norm(), 0.3) << v;
  for (int v = 0; v < s.num_vertices(); ++v) {
    if (std::find(broken.begin(), broken.end(), v) == broken.end()) {
      EXPECT_EQ(r.map[v], v);
    }
  }
}

TEST(CorrespondCompose, MapsThroughTheReference) {
  const Surface ref = test::icosphere(2);
  const int n = ref.num_vertices();
  std::vector<int> a(n), b(n);
  // A is the reference reversed, B the reference shifted by one: a -> b with ref(b) == ref(a).
  for (int i = 0; i < n; ++i) a[i] = n - 1 - i, b[i] = (i + 1) % n;
  const std::vector<int> m = cr::compose_through_reference(a, b, ref);
  for (int i = 0; i < n; ++i) EXPECT_EQ(b[m[i]], a[i]);
  // A reference vertex no target vertex maps to goes to a neighbour's preimage.
  std::vector<int> b2(n - 1);
  for (int i = 0; i < n - 1; ++i) b2[i] = i + 1;  // nobody maps to reference vertex 0
  const std::vector<int> m2 = cr::compose_through_reference({0}, b2, ref);
  EXPECT_LT((ref.vertices[b2[m2[0]]] - ref.vertices[0]).norm(), 1.0);
}

// A sphere bent and stretched: the same connectivity, ground truth the identity.
Surface deformed_correspond_sphere(std::mt19937& rng, int subdivisions) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Surface s = test::icosphere(subdivisions);
  const Vec3 scale(1 + 0.1 * u(rng), 1 + 0.1 * u(rng), 1 + 0.1 * u(rng));
  const double bend = 0.15 * u(rng), twist = 0.2 * u(rng);
  for (Vec3& p : s.vertices) {
    p = p.cwiseProduct(scale);
    p.y() += bend * p.x() * p.x();
    const double a = twist * p.y();
    p = Vec3(std::cos(a) * p.x() - std::sin(a) * p.z(), p.y(), std::sin(a) * p.x() + std::cos(a) * p.z());
    // A lopsided bump so that the shape has no symmetry the network could confuse.
    p *= 1 + 0.3 * std::max(0.0, p.x() + p.y() + 0.5 * p.z() - 0.6);
  }
  return s;
}

cr::CorrespondModel tiny_correspond_model(const Surface& reference, cr::FeatureKind features) {
  cr::CorrespondModel m;
  m.features = features;
  m.reference = reference;
  m.reference_name = "sphere";
  m.shape.reference_vertices = reference.num_vertices();
  m.shape.input_dim = 3;
  m.shape.kernels = 8;
  return m;
}

TEST(CorrespondNetwork, TinyModelLearnsAToyCorrespondence) {
  // One thread: on a loaded machine a second OpenMP thread mostly spins waiting for the first.
  cr::set_torch_threads(1);
  std::mt19937 rng(3);
  const Surface reference = test::icosphere(3);  // 258 vertices
  cr::CorrespondModel model = tiny_correspond_model(reference, cr::FeatureKind::Xyz);
  std::vector<cr::TrainSample> train;
  for (int i = 0; i < 12; ++i) {
    const Surface s = deformed_correspond_sphere(rng, 3);
    cr::TrainSample t;
    t.input = cr::prepare_input(Mesh::from_surface(s), s, model);
    t.target.resize(s.num_vertices());
    for (int v = 0; v < s.num_vertices(); ++v) t.target[v] = v;
    train.push_back(std::move(t));
  }
  cr::Network net(model.shape, 1);
  cr::TrainOptions o;
  o.steps = 400;  // about 8 s of CPU in a release build
  // The paper's 1e-2 learns this toy more slowly (argmax 40% after 200 steps, 45% at 3e-3).
  o.learning_rate = 3e-3;
  std::vector<cr::StepLoss> log;
  net.train(train, o, [&](const cr::StepLoss& s) {
    log.push_back(s);
    return true;
  });
  ASSERT_EQ(static_cast<int>(log.size()), o.steps);
  double first = 0, last = 0;
  for (int i = 0; i < 10; ++i) first += log[i].classification, last += log[log.size() - 1 - i].classification;
  // The first steps sit near log(258) = 5.55.
  EXPECT_GT(first / last, 5.0) << first / 10 << " -> " << last / 10;
  EXPECT_GT(log.back().topo, 0.0);
  EXPECT_TRUE(std::isfinite(log.back().topo));

  // Unseen deformations: most vertices land exactly on their own reference vertex.
  model.weights = net.weights();
  const cr::Network loaded = cr::network_from_model(model);
  double argmax_right = 0, lap_right = 0, total = 0;
  for (int i = 0; i < 3; ++i) {
    const Surface s = deformed_correspond_sphere(rng, 3);
    cr::MapOptions argmax;
    argmax.assignment = cr::Assignment::Argmax;
    argmax.refine = false;
    const cr::ReferenceMap a = cr::map_to_reference(loaded, model, Mesh::from_surface(s), argmax);
    cr::MapOptions lap;
    lap.refine = false;
    const cr::ReferenceMap l = cr::map_to_reference(loaded, model, Mesh::from_surface(s), lap);
    for (int v = 0; v < s.num_vertices(); ++v) {
      argmax_right += a.map[v] == v;
      lap_right += l.map[v] == v;
      total += 1;
    }
  }
  // Measured: argmax 58.5%, LAP (Eq. 5 on 16 candidates) 74.3% exactly right.
  EXPECT_GT(argmax_right / total, 0.45) << "lap " << lap_right / total;
  EXPECT_GT(lap_right / total, 0.62) << "argmax " << argmax_right / total;
  EXPECT_GT(lap_right, argmax_right + 0.05 * total);
}

// The same path as the test above (training, the model's weights, a map with the LAP and the
// refinement) at a size the sanitizer run can afford; that run leaves the long training out.
TEST(CorrespondNetwork, AFewStepsLowerTheLossAndGiveAValidMap) {
  cr::set_torch_threads(1);
  std::mt19937 rng(5);
  const Surface reference = test::icosphere(2);  // 162 vertices
  cr::CorrespondModel model = tiny_correspond_model(reference, cr::FeatureKind::Xyz);
  std::vector<cr::TrainSample> train;
  for (int i = 0; i < 3; ++i) {
    const Surface s = deformed_correspond_sphere(rng, 2);
    cr::TrainSample t;
    t.input = cr::prepare_input(Mesh::from_surface(s), s, model);
    t.target.resize(s.num_vertices());
    for (int v = 0; v < s.num_vertices(); ++v) t.target[v] = v;
    train.push_back(std::move(t));
  }
  cr::Network net(model.shape, 1);
  cr::TrainOptions o;
  o.steps = 40;
  o.learning_rate = 3e-3;
  std::vector<cr::StepLoss> log;
  net.train(train, o, [&](const cr::StepLoss& s) {
    log.push_back(s);
    return true;
  });
  ASSERT_EQ(static_cast<int>(log.size()), o.steps);
  double first = 0, last = 0;
  for (int i = 0; i < 5; ++i) first += log[i].classification, last += log[log.size() - 1 - i].classification;
  EXPECT_LT(last, first) << first / 5 << " -> " << last / 5;
  for (const cr::StepLoss& s : log) ASSERT_TRUE(std::isfinite(s.classification) && std::isfinite(s.topo));

  model.weights = net.weights();
  const cr::Network loaded = cr::network_from_model(model);
  const Surface s = deformed_correspond_sphere(rng, 2);
  const cr::ReferenceMap m = cr::map_to_reference(loaded, model, Mesh::from_surface(s));
  const int n = reference.num_vertices();
  ASSERT_EQ(static_cast<int>(m.map.size()), s.num_vertices());
  ASSERT_EQ(m.assigned.size(), m.map.size());
  for (int v = 0; v < s.num_vertices(); ++v) {
    ASSERT_GE(m.map[v], 0);
    ASSERT_LT(m.map[v], n);
  }
  // The LAP's map is injective but for the vertices it left on their argmax.
  const std::set<int> distinct(m.assigned.begin(), m.assigned.end());
  EXPECT_GE(static_cast<int>(distinct.size()), s.num_vertices() - m.lap_kept_argmax) << m.lap_kept_argmax << " kept";
  EXPECT_LT(m.lap_kept_argmax, s.num_vertices());
}

TEST(CorrespondModelFile, RoundTripsAndRefusesBadFiles) {
  const auto dir = test::temp_dir("correspond_model");
  const Surface reference = test::icosphere(1);
  cr::CorrespondModel m = tiny_correspond_model(reference, cr::FeatureKind::Xyz);
  cr::Network net(m.shape, 5);
  m.weights = net.weights();
  m.training = {{"note", "test"}};
  const fs::path path = dir / "m.gcm";
  cr::save_correspond_model(m, path);
  const cr::CorrespondModel back = cr::load_correspond_model(path);
  ASSERT_EQ(back.weights.size(), m.weights.size());
  for (std::size_t i = 0; i < m.weights.size(); ++i) {
    EXPECT_EQ(back.weights[i].name, m.weights[i].name);
    EXPECT_EQ(back.weights[i].data, m.weights[i].data);
  }
  EXPECT_EQ(back.reference.num_vertices(), reference.num_vertices());
  EXPECT_EQ(back.training["note"], "test");

  const std::string bytes = test::read_file(path);
  auto refused = [&](const std::string& content, const std::string& says) {
    const fs::path bad = dir / "bad.gcm";
    test::write_file(bad, content);
    try {
      cr::load_correspond_model(bad);
      ADD_FAILURE() << "accepted a file that should say " << says;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(says), std::string::npos) << e.what();
      EXPECT_EQ(std::string(e.what()).find('\n'), std::string::npos);
    }
  };
  refused(bytes.substr(0, bytes.size() / 2), "checksum");
  refused(bytes.substr(0, 10), "truncated");
  std::string other = bytes;
  other[8] = 2;  // version 2
  refused(other, "version 2");
  std::string flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x40;
  refused(flipped, "checksum");
  refused("not a model at all", "signature");
}

}  // namespace
}  // namespace graft
