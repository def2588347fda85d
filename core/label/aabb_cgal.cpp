// Queries against CGAL's AABB tree of a mesh's triangles: ray casts for the shape diameter
// function, closest points for the reflective symmetry plane. The only CGAL translation unit of
// core/label (a CGAL translation unit is slow to compile, so it stays narrow).
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/AABB_triangle_primitive.h>
#include <CGAL/Simple_cartesian.h>
#include <tbb/parallel_for.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <nlopt.hpp>
#include <random>

#include "core/label/features.hpp"

namespace graft::label {
namespace {

using K = CGAL::Simple_cartesian<double>;
using Point = K::Point_3;
using Triangle = K::Triangle_3;
using Iterator = std::vector<Triangle>::const_iterator;
using Primitive = CGAL::AABB_triangle_primitive<K, Iterator>;
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, Primitive>>;

// The mesh's triangles and their tree (the tree refers to the triangles, so both live here).
struct MeshTree {
  std::vector<Triangle> tris;
  Tree tree;
  explicit MeshTree(const Surface& s) {
    tris.reserve(s.faces.size());
    auto pt = [&](int v) { return Point(s.vertices[v].x(), s.vertices[v].y(), s.vertices[v].z()); };
    for (const Tri& t : s.faces) tris.emplace_back(pt(t[0]), pt(t[1]), pt(t[2]));
    tree.insert(tris.begin(), tris.end());
    tree.build();
  }
};

// Directions spread over a cone of half-angle `half` around +z (a golden-angle spiral), first
// the axis itself.
std::vector<Vec3> cone_directions(int count, double half) {
  std::vector<Vec3> dirs;
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  const double cos_min = std::cos(half);
  for (int i = 0; i < count; ++i) {
    const double t = count > 1 ? static_cast<double>(i) / (count - 1) : 0.0;
    const double z = 1.0 - t * (1.0 - cos_min);
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    dirs.emplace_back(r * std::cos(golden * i), r * std::sin(golden * i), z);
  }
  return dirs;
}

std::vector<double> cast(const Tree& tree, const std::vector<Triangle>& tris, const FaceGraph& g,
                         const std::vector<Vec3>& cone, double sign, int* valid_faces) {
  const int nf = static_cast<int>(g.area.size());
  std::vector<double> out(nf, -1.0);
  std::vector<int> ok(nf, 0);
  tbb::parallel_for(0, nf, [&](int f) {
    const Vec3 axis = -sign * g.normal[f];
    // An orthonormal frame around the axis.
    const Vec3 helper = std::abs(axis.x()) < 0.9 ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
    const Vec3 u = axis.cross(helper).normalized();
    const Vec3 v = axis.cross(u);
    const Vec3& c = g.centroid[f];
    const Point origin(c.x(), c.y(), c.z());
    std::vector<double> lengths;
    lengths.reserve(cone.size());
    for (const Vec3& d0 : cone) {
      const Vec3 d = d0.x() * u + d0.y() * v + d0.z() * axis;
      const K::Ray_3 ray(origin, K::Vector_3(d.x(), d.y(), d.z()));
      const auto hit = tree.first_intersection(ray, [&](Iterator id) { return id - tris.begin() == f; });
      if (!hit) continue;
      const Point* p = boost::get<Point>(&hit->first);
      if (!p) continue;
      const int h = static_cast<int>(hit->second - tris.begin());
      // A ray that leaves the volume exits through the back of a face: its normal (outward,
      // flipped by `sign`) points along the ray. Hitting a front face means it went out first.
      if (sign * g.normal[h].dot(d) <= 0) continue;
      lengths.push_back(std::sqrt(CGAL::squared_distance(origin, *p)));
    }
    if (lengths.empty()) return;
    std::nth_element(lengths.begin(), lengths.begin() + lengths.size() / 2, lengths.end());
    out[f] = lengths[lengths.size() / 2];
    ok[f] = 1;
  });
  *valid_faces = 0;
  for (int x : ok) *valid_faces += x;
  return out;
}

}  // namespace

std::vector<double> shape_diameter(const Surface& s, const FaceGraph& g, int rays, double cone_degrees) {
  const int nf = s.num_faces();
  if (nf == 0) return {};
  const MeshTree mt(s);
  const Tree& tree = mt.tree;
  const std::vector<Triangle>& tris = mt.tris;
  const auto cone = cone_directions(std::max(1, rays), 0.5 * cone_degrees * M_PI / 180.0);
  int valid = 0;
  std::vector<double> sdf = cast(tree, tris, g, cone, 1.0, &valid);
  // Inward-facing normals (a mesh oriented inside out): most rays would escape. Cast outward.
  if (valid < nf / 3) {
    int valid_flipped = 0;
    std::vector<double> flipped = cast(tree, tris, g, cone, -1.0, &valid_flipped);
    if (valid_flipped > valid) sdf.swap(flipped);
  }
  std::vector<double> found;
  for (double x : sdf)
    if (x >= 0) found.push_back(x);
  double median = 0.0;
  if (!found.empty()) {
    std::nth_element(found.begin(), found.begin() + found.size() / 2, found.end());
    median = found[found.size() / 2];
  } else {
    median = std::sqrt(g.total_area) * 0.1;  // an open sheet: no inside anywhere
  }
  for (double& x : sdf)
    if (x < 0) x = median;
  return sdf;
}

namespace {

// How far the mesh is from being its own mirror image in the plane n.x = offset: the mean over
// surface samples of the squared distance from each mirrored sample to the surface, capped at
// `cap` (parts without a counterpart cost the same however far off they are), over cap^2.
// 0 for a perfect mirror, 1 when nothing matches. Deterministic: distances are summed in order.
// A plane that most samples lie in (a flat sheet's own plane) mirrors the mesh onto itself
// trivially; it costs 1, as if nothing matched.
double mirror_cost(const Tree& tree, const std::vector<Vec3>& samples, std::size_t count, const Vec3& n, double offset,
                   double cap, std::vector<double>& scratch) {
  count = std::min(count, samples.size());
  scratch.assign(count, 0.0);
  const double cap2 = cap * cap, flat = 0.02 * cap;
  std::atomic<int> in_plane{0};
  tbb::parallel_for(std::size_t{0}, count, [&](std::size_t i) {
    const Vec3& p = samples[i];
    const double h = n.dot(p) - offset;
    if (std::abs(h) < flat) in_plane.fetch_add(1, std::memory_order_relaxed);
    const Vec3 q = p - 2.0 * h * n;
    const double d2 = tree.squared_distance(Point(q.x(), q.y(), q.z()));
    scratch[i] = std::min(d2, cap2) / cap2;
  });
  if (count == 0 || 2 * in_plane.load() > static_cast<int>(count)) return 1.0;
  double sum = 0;
  for (double x : scratch) sum += x;
  return sum / static_cast<double>(count);
}

}  // namespace

// The search in its three steps (samples, coarse candidates, refinement), each commented below;
// they share the AABB tree, the samples and the principal frame.
// NOLINTNEXTLINE(readability-function-size): see above.
SymmetryPlane reflective_symmetry(const Surface& s, const FaceGraph& g) {
  SymmetryPlane out;
  const int nf = s.num_faces();
  if (nf == 0 || !(g.total_area > 0)) return out;
  MeshTree mt(s);
  mt.tree.accelerate_distance_queries();  // built here, so the parallel queries below only read
  const Tree& tree = mt.tree;
  const double sqrt_area = std::sqrt(g.total_area);
  // Random points spread over the surface by area (a fixed seed: the same mesh, the same plane).
  // Sample counts and evaluations are kept low: each mirrored sample is one closest-point query,
  // far slower under the sanitizers; a few hundred samples fix a plane to a fraction of a degree
  // on the PSB birds (docs/LABELING.md).
  constexpr std::size_t kSamples = 1024, kCoarseSamples = 256, kRefineSamples = 256;
  std::vector<double> cumulative(nf);
  double acc = 0;
  for (int f = 0; f < nf; ++f) cumulative[f] = acc += g.area[f];
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  std::vector<Vec3> samples;
  samples.reserve(kSamples);
  for (std::size_t i = 0; i < kSamples; ++i) {
    const int f =
        static_cast<int>(std::lower_bound(cumulative.begin(), cumulative.end(), uni(rng) * acc) - cumulative.begin());
    const Tri& t = s.faces[std::min(f, nf - 1)];
    double a = uni(rng), b = uni(rng);
    if (a + b > 1) a = 1 - a, b = 1 - b;
    samples.push_back(s.vertices[t[0]] + a * (s.vertices[t[1]] - s.vertices[t[0]]) +
                      b * (s.vertices[t[2]] - s.vertices[t[0]]));
  }
  // Candidate planes through the area centroid: the principal axes, and directions spread over a
  // hemisphere in the principal frame. Each axis points to the side its samples lean to (the sign
  // of their third moment), so a turned mesh gets the same candidates unless it is symmetric
  // about an axis's normal plane, and then either sign finds that plane.
  Vec3 centre = Vec3::Zero();
  for (int f = 0; f < nf; ++f) centre += g.area[f] * g.centroid[f];
  centre /= g.total_area;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const Vec3& p : samples) cov += (p - centre) * (p - centre).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
  Eigen::Matrix3d axes = es.eigenvectors();
  for (int k = 0; k < 3; ++k) {
    double skew = 0;
    for (const Vec3& p : samples) skew += std::pow((p - centre).dot(axes.col(k)), 3);
    if (skew < 0) axes.col(k) *= -1.0;
  }
  if (axes.determinant() < 0) axes.col(0) *= -1.0;  // a rotation, so the spiral is not mirrored
  std::vector<Vec3> normals{axes.col(0), axes.col(1), axes.col(2)};
  constexpr int kHemisphere = 96;
  const double golden = M_PI * (3.0 - std::sqrt(5.0));
  for (int i = 0; i < kHemisphere; ++i) {
    const double z = 1.0 - (i + 0.5) / kHemisphere;
    const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
    normals.push_back(axes * Vec3(r * std::cos(golden * i), r * std::sin(golden * i), z));
  }
  const double cap = 0.05 * sqrt_area;
  std::vector<double> scratch;
  std::vector<std::pair<double, int>> coarse;
  for (int i = 0; i < static_cast<int>(normals.size()); ++i)
    coarse.emplace_back(mirror_cost(tree, samples, kCoarseSamples, normals[i], normals[i].dot(centre), cap, scratch),
                        i);
  std::sort(coarse.begin(), coarse.end());
  // Refine the best three distinct candidates (at least 15 degrees apart) by Nelder-Mead over
  // the normal's tilt and the plane's offset; the final score is on every sample. (With two
  // starts, 64 directions and 128 coarse samples, PSB Human 9 got a plane of cost 0.40 instead
  // of 0.32, and the Human rows lost 4 points.)
  std::vector<Vec3> starts;
  for (const auto& [cost, i] : coarse) {
    if (starts.size() == 3) break;
    bool distinct = true;
    for (const Vec3& n : starts) distinct = distinct && std::abs(n.dot(normals[i])) < std::cos(15 * M_PI / 180);
    if (distinct) starts.push_back(normals[i]);
  }
  out.cost = 2.0;
  for (const Vec3& n0 : starts) {
    // The simplex's frame from the principal axis least aligned with n0: it turns with the mesh.
    int least = 0;
    for (int k = 1; k < 3; ++k)
      if (std::abs(axes.col(k).dot(n0)) < std::abs(axes.col(least).dot(n0))) least = k;
    const Vec3 u = (axes.col(least) - axes.col(least).dot(n0) * n0).normalized(), v = n0.cross(u);
    auto plane_at = [&](const std::vector<double>& x, Vec3* n, double* offset) {
      *n = (n0 + x[0] * u + x[1] * v).normalized();
      *offset = n->dot(centre) + x[2] * sqrt_area;
    };
    struct Ctx {
      decltype(plane_at)* plane;
      const Tree* tree;
      const std::vector<Vec3>* samples;
      double cap;
      std::vector<double>* scratch;
    } ctx{&plane_at, &tree, &samples, cap, &scratch};
    nlopt::opt opt(nlopt::LN_NELDERMEAD, 3);
    opt.set_min_objective(
        [](const std::vector<double>& x, std::vector<double>&, void* data) {
          const Ctx& c = *static_cast<Ctx*>(data);
          Vec3 n;
          double offset = 0;
          (*c.plane)(x, &n, &offset);
          return mirror_cost(*c.tree, *c.samples, kRefineSamples, n, offset, c.cap, *c.scratch);
        },
        &ctx);
    opt.set_initial_step(std::vector<double>{0.08, 0.08, 0.02});
    opt.set_maxeval(30);
    opt.set_xtol_abs(1e-3);
    std::vector<double> x{0.0, 0.0, 0.0};
    double cost = 2.0;
    try {
      opt.optimize(x, cost);
    } catch (const std::exception&) {
      // Roundoff-limited stops: x holds the best point found.
    }
    Vec3 n;
    double offset = 0;
    plane_at(x, &n, &offset);
    cost = mirror_cost(tree, samples, samples.size(), n, offset, cap, scratch);
    if (cost < out.cost) out = {n, offset, cost};
  }
  return out;
}

}  // namespace graft::label
