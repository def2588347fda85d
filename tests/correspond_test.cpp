// core/correspond: the LAP against brute force, LLE weights, the input graph and its Graclus
// coarsening, the refinement, the model file (and its version 1), a tiny network that must learn
// a toy correspondence, the same path at a size the sanitizer run can afford (single and multi
// scale), and a resumed training that takes the steps of an uninterrupted one.
#include <gtest/gtest.h>

#include <algorithm>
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
#include "core/mesh/adjacency.hpp"
#include "core/mesh/mesh.hpp"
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
  other[8] = 3;  // a version after this build's
  refused(other, "version 3");
  other[8] = 0;
  refused(other, "version 0");
  std::string flipped = bytes;
  flipped[bytes.size() / 2] ^= 0x40;
  refused(flipped, "checksum");
  refused("not a model at all", "signature");

  // A header whose network is not the one the weights belong to, and one no network is built
  // with: refused at load, before a network is made of them.
  cr::CorrespondModel wider = m;
  wider.shape.widths[4] = 300;
  cr::save_correspond_model(wider, dir / "wider.gcm");
  refused(test::read_file(dir / "wider.gcm"), "do not match");
  cr::CorrespondModel huge = m;
  huge.shape.widths[4] = 1 << 20;
  cr::save_correspond_model(huge, dir / "huge.gcm");
  refused(test::read_file(dir / "huge.gcm"), "bad shape");
  cr::CorrespondModel multi = m;
  multi.shape.architecture = cr::Architecture::MultiScale;
  cr::save_correspond_model(multi, dir / "multi.gcm");
  refused(test::read_file(dir / "multi.gcm"), "bad shape");  // a single-scale widths list
}

// A version-1 file (single scale, no architecture, no optimizer state; the fuzz seed written the
// way the first writer did) still loads and runs.
TEST(CorrespondModelFile, ReadsVersionOne) {
  const fs::path path = fs::path(GRAFT_SOURCE_DIR) / "fuzz/corpus/correspond_model/single_labels_v1.gcm";
  const std::string bytes = test::read_file(path);
  ASSERT_GE(bytes.size(), 12u);
  ASSERT_EQ(bytes[8], 1) << "the seed is not a version-1 file";
  const cr::CorrespondModel m = cr::load_correspond_model(path);
  EXPECT_EQ(m.shape.architecture, cr::Architecture::SingleScale);
  EXPECT_TRUE(m.optimizer.empty());
  EXPECT_EQ(m.weights.size(), cr::expected_weight_shapes(m.shape).size());
  ASSERT_EQ(m.label_names.size(), 2u);
  const cr::Network net = cr::network_from_model(m);
  Mesh mesh = Mesh::from_surface(m.reference);
  Labels labels;
  labels.names = m.label_names;
  labels.face.assign(m.reference.faces.size(), 0);
  labels.face[0] = 1;
  mesh.set_labels(labels);
  cr::MapOptions o;
  const cr::ReferenceMap r = cr::map_to_reference(net, m, mesh, o);
  ASSERT_EQ(static_cast<int>(r.map.size()), m.reference.num_vertices());
  for (int v : r.map) {
    EXPECT_GE(v, 0);
    EXPECT_LT(v, m.reference.num_vertices());
  }
}

// Graclus pairs neighbours: every cluster is one node or two adjacent ones, each node in exactly
// one, the level about half the size, and the clusters' graph symmetric and without self-loops.
TEST(CorrespondGraph, GraclusPairsNeighboursAndHalvesTheGraph) {
  const Surface s = test::icosphere(3);  // 642 vertices
  const Csr adj = vertex_neighbours(s.faces, s.num_vertices());
  const cr::CoarseLevel c = cr::graclus_coarsen(adj, s.vertices);
  ASSERT_EQ(static_cast<int>(c.parent.size()), s.num_vertices());
  ASSERT_EQ(static_cast<int>(c.members.size()), c.nodes);
  std::vector<int> seen(s.num_vertices(), 0);
  int pairs = 0;
  for (int k = 0; k < c.nodes; ++k) {
    const auto [a, b] = c.members[k];
    EXPECT_EQ(c.parent[a], k);
    EXPECT_EQ(c.parent[b], k);
    ++seen[a];
    if (b != a) {
      ++seen[b], ++pairs;
      const auto row = adj[a];
      EXPECT_NE(std::find(row.begin(), row.end(), b), row.end()) << a << " and " << b << " are not neighbours";
    }
    EXPECT_LT((c.points[k] - 0.5 * (s.vertices[a] + s.vertices[b])).norm(), 1e-12);
  }
  for (int v = 0; v < s.num_vertices(); ++v) EXPECT_EQ(seen[v], 1) << v;
  // A greedy matching on a triangulated sphere pairs most nodes.
  EXPECT_GT(pairs, s.num_vertices() * 2 / 5);
  EXPECT_LT(c.nodes, s.num_vertices() * 3 / 5);
  for (int k = 0; k < c.nodes; ++k)
    for (int j : c.adjacency[k]) {
      EXPECT_NE(j, k);
      const auto back = c.adjacency[j];
      EXPECT_NE(std::find(back.begin(), back.end(), k), back.end());
    }
  const cr::Neighbourhoods nb = cr::nearest_along_graph(c.adjacency, c.points, 6);
  EXPECT_EQ(nb.rows, c.nodes);
  for (int k = 0; k < c.nodes; ++k)
    for (int j = 0; j < 6; ++j) EXPECT_NE(nb.row(k)[j], k);
}

// The multi-scale network's path at a sanitizer-affordable size: its input carries two coarser
// levels, a few steps lower the loss, and the map it gives is valid.
TEST(CorrespondNetwork, MultiScaleLowersTheLossAndGivesAValidMap) {
  cr::set_torch_threads(1);
  std::mt19937 rng(7);
  const Surface reference = test::icosphere(2);  // 162 vertices
  cr::CorrespondModel model = tiny_correspond_model(reference, cr::FeatureKind::Xyz);
  model.shape.architecture = cr::Architecture::MultiScale;
  model.shape.widths = cr::multi_scale_widths();
  std::vector<cr::TrainSample> train;
  for (int i = 0; i < 3; ++i) {
    const Surface s = deformed_correspond_sphere(rng, 2);
    cr::TrainSample t;
    t.input = cr::prepare_input(Mesh::from_surface(s), s, model);
    t.target.resize(s.num_vertices());
    for (int v = 0; v < s.num_vertices(); ++v) t.target[v] = v;
    train.push_back(std::move(t));
  }
  ASSERT_EQ(train[0].input.coarse.size(), static_cast<std::size_t>(cr::kMultiScaleLevels));
  EXPECT_LT(train[0].input.coarse[0].neighbours.rows, reference.num_vertices() * 3 / 5);
  EXPECT_LT(train[0].input.coarse[1].neighbours.rows, train[0].input.coarse[0].neighbours.rows * 3 / 5);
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
  EXPECT_LT(last, 0.9 * first) << first / 5 << " -> " << last / 5;

  model.weights = net.weights();
  const auto dir = test::temp_dir("correspond_multi");
  cr::save_correspond_model(model, dir / "multi.gcm");
  const cr::CorrespondModel back = cr::load_correspond_model(dir / "multi.gcm");
  EXPECT_EQ(back.shape.architecture, cr::Architecture::MultiScale);
  const cr::Network loaded = cr::network_from_model(back);
  const Surface s = deformed_correspond_sphere(rng, 2);
  const cr::ReferenceMap m = cr::map_to_reference(loaded, back, Mesh::from_surface(s));
  ASSERT_EQ(static_cast<int>(m.map.size()), s.num_vertices());
  for (int v : m.map) {
    ASSERT_GE(v, 0);
    ASSERT_LT(v, reference.num_vertices());
  }
  // The same weights give the same probabilities after the round trip through the file.
  const cr::NetInput in = cr::prepare_input(Mesh::from_surface(s), s, back);
  const cr::Candidates a = net.predict(in, 4), b = loaded.predict(in, 4);
  EXPECT_EQ(a.column, b.column);
}

// A run stopped after 3 steps and resumed from its checkpoint (weights and Adam's state through
// the model file) ends with the weights of an uninterrupted 6-step run; restarting Adam's moments
// instead ends elsewhere.
TEST(CorrespondNetwork, ResumeKeepsAdamsStateAndMatchesAnUninterruptedRun) {
  cr::set_torch_threads(1);
  std::mt19937 rng(9);
  const Surface reference = test::icosphere(1);  // 42 vertices
  cr::CorrespondModel model = tiny_correspond_model(reference, cr::FeatureKind::Xyz);
  std::vector<cr::TrainSample> train;
  for (int i = 0; i < 3; ++i) {
    const Surface s = deformed_correspond_sphere(rng, 1);
    cr::TrainSample t;
    t.input = cr::prepare_input(Mesh::from_surface(s), s, model);
    t.target.resize(s.num_vertices());
    for (int v = 0; v < s.num_vertices(); ++v) t.target[v] = v;
    train.push_back(std::move(t));
  }
  cr::TrainOptions o;
  o.steps = 6;
  o.learning_rate = 3e-3;
  cr::Network whole(model.shape, 2);
  whole.train(train, o, nullptr);

  cr::Network first(model.shape, 2);
  cr::TrainOptions half = o;
  half.steps = 3;
  first.train(train, half, nullptr);
  cr::CorrespondModel checkpoint = model;
  checkpoint.weights = first.weights();
  checkpoint.optimizer = first.optimizer_state();
  EXPECT_EQ(checkpoint.optimizer.size(), 3 * checkpoint.weights.size());
  const auto dir = test::temp_dir("correspond_resume");
  cr::save_correspond_model(checkpoint, dir / "m.checkpoint");
  const cr::CorrespondModel ck = cr::load_correspond_model(dir / "m.checkpoint");

  auto resumed = [&](bool with_state) {
    cr::Network net(model.shape, 99);  // other initial weights: all must come from the checkpoint
    net.set_weights(ck.weights);
    if (with_state) net.set_optimizer_state(ck.optimizer);
    cr::TrainOptions rest = o;
    rest.first_step = 3;
    net.train(train, rest, nullptr);
    return net.weights();
  };
  auto largest_difference = [](const std::vector<cr::NamedTensor>& a, const std::vector<cr::NamedTensor>& b) {
    float d = 0;
    for (std::size_t t = 0; t < a.size(); ++t)
      for (std::size_t i = 0; i < a[t].data.size(); ++i) d = std::max(d, std::abs(a[t].data[i] - b[t].data[i]));
    return d;
  };
  const std::vector<cr::NamedTensor> reference_weights = whole.weights();
  const float kept = largest_difference(resumed(true), reference_weights);
  const float restarted = largest_difference(resumed(false), reference_weights);
  EXPECT_LT(kept, 1e-6f) << "restarted moments differ by " << restarted;
  // Adam's first steps move every weight by about the learning rate; restarted moments repeat them.
  EXPECT_GT(restarted, 1e-4f);

  // A state that names another network is refused.
  std::vector<cr::NamedTensor> bad = ck.optimizer;
  bad[1].shape = {1};
  bad[1].data = {0.f};
  cr::Network other(model.shape, 3);
  EXPECT_THROW(other.set_optimizer_state(bad), InputError);
}

}  // namespace
}  // namespace graft
