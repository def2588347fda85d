#include "core/label/features.hpp"

#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/geodesic/geodesic.hpp"

namespace graft::label {
namespace {

constexpr int kPerScale = 9;                           // 3 PCA ratios, 5 curvature values, normal spread
constexpr int kDistanceBins = SourceGeometry::kRings;  // geodesic shape context: distance x angle bins
constexpr int kAngleBins = 3;
constexpr double kDistanceEdges[kDistanceBins - 1] = {0.1, 0.2, 0.4, 0.8};  // x sqrt(area)
// Spin image bins: distance from the normal axis in [0, r] x height along the normal in [-r, r].
constexpr int kSpinRadial = 5, kSpinHeight = 5, kSpin = kSpinRadial * kSpinHeight;

int feature_count(const FeatureOptions& o) {
  return static_cast<int>(o.scales.size()) * kPerScale + 3 + 3 + kDistanceBins * kAngleBins + (o.symmetry ? 3 : 0) +
         (o.spin && !o.scales.empty() ? kSpin : 0);
}

// Euclidean farthest-point samples over the vertices: sources spread evenly over the surface
// independently of scale and of vertex density.
std::vector<int> farthest_points(const Surface& s, int count) {
  const int nv = s.num_vertices();
  std::vector<int> out;
  if (nv == 0) return out;
  count = std::min(count, nv);
  std::vector<double> d(nv, std::numeric_limits<double>::infinity());
  int next = 0;
  for (int k = 0; k < count; ++k) {
    out.push_back(next);
    int best = 0;
    for (int v = 0; v < nv; ++v) {
      d[v] = std::min(d[v], (s.vertices[v] - s.vertices[next]).squaredNorm());
      if (d[v] > d[best]) best = v;
    }
    next = best;
  }
  return out;
}

// PCA and curvature features of one face's neighbourhoods: the faces reached across edges from
// `f` whose centroids lie within the largest radius, accumulated in order of distance so that
// each scale is a prefix. With `spin`, the kSpin values after them are the spin image of the
// largest neighbourhood (Johnson and Hebert 1999, a feature of Kalogerakis et al. 2010): where
// the surface around lies in the face's cylindrical frame, which tells a part's base, where
// the surface turns away (a fin or a limb leaving the body), from its flat or convex middle.
// Written here: it reuses the neighbourhood gathered for PCA, which no library would.
struct Scratch {
  std::vector<int> stamp;
  int tick = 0;
  std::vector<std::pair<double, int>> found;
  std::vector<int> queue;
};

void local_features(const FaceGraph& g, int f, const std::vector<double>& radii, double sqrt_area, bool spin,
                    Scratch& sc, float* out) {
  const int nf = static_cast<int>(g.area.size());
  if (static_cast<int>(sc.stamp.size()) != nf) sc.stamp.assign(nf, 0);
  ++sc.tick;
  const double rmax2 = radii.back() * radii.back();
  const Vec3& c = g.centroid[f];
  sc.found.clear();
  sc.queue.assign(1, f);
  sc.stamp[f] = sc.tick;
  for (std::size_t q = 0; q < sc.queue.size(); ++q) {
    const int h = sc.queue[q];
    const double d2 = (g.centroid[h] - c).squaredNorm();
    sc.found.emplace_back(d2, h);
    for (int n : g.adjacent[h]) {
      if (sc.stamp[n] == sc.tick) continue;
      sc.stamp[n] = sc.tick;
      if ((g.centroid[n] - c).squaredNorm() <= rmax2) sc.queue.push_back(n);
    }
  }
  std::sort(sc.found.begin(), sc.found.end());
  // Local frame of the face: height along its normal, (u, v) in its plane.
  const Vec3& n = g.normal[f];
  const Vec3 helper = std::abs(n.x()) < 0.9 ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
  const Vec3 e1 = n.cross(helper).normalized(), e2 = n.cross(e1);
  double w = 0, normal_sum = 0;
  Vec3 sp = Vec3::Zero();
  Eigen::Matrix3d spp = Eigen::Matrix3d::Zero();
  Eigen::Matrix<double, 6, 6> ata = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> atb = Eigen::Matrix<double, 6, 1>::Zero();
  std::size_t next = 0;
  for (std::size_t s = 0; s < radii.size(); ++s) {
    const double r = radii[s], r2 = r * r;
    for (; next < sc.found.size() && sc.found[next].first <= r2; ++next) {
      const int h = sc.found[next].second;
      const double a = g.area[h] / (sqrt_area * sqrt_area);
      const Vec3 p = (g.centroid[h] - c) / r;  // unitless: the fit is the same at any scale
      w += a;
      sp += a * p;
      spp += a * p * p.transpose();
      normal_sum += a * g.normal[h].dot(n);
      const double x = p.dot(e1), y = p.dot(e2), z = p.dot(n);
      Eigen::Matrix<double, 6, 1> m;
      m << x * x, x * y, y * y, x, y, 1.0;
      ata += a * m * m.transpose();
      atb += a * z * m;
    }
    float* o = out + s * kPerScale;
    if (w <= 0) {
      std::fill(o, o + kPerScale, 0.0f);
      continue;
    }
    const Vec3 mean = sp / w;
    const Eigen::Matrix3d cov = spp / w - mean * mean.transpose();
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov, Eigen::EigenvaluesOnly);
    const Vec3 ev = es.eigenvalues().cwiseMax(0.0);  // ascending
    const double l1 = ev[2] + 1e-12, sum = ev.sum() + 1e-12;
    o[0] = static_cast<float>(ev[1] / l1);
    o[1] = static_cast<float>(ev[0] / l1);
    o[2] = static_cast<float>(ev[0] / sum);
    // Least-squares quadric z = a x^2 + b xy + c y^2 + d x + e y + f (ridge-regularized so a
    // neighbourhood of a few faces stays solvable); curvatures in units of 1/r, i.e. k * r.
    Eigen::Matrix<double, 6, 6> reg = ata;
    reg.diagonal().array() += 1e-6 * (ata.trace() + 1e-12);
    const Eigen::Matrix<double, 6, 1> q = reg.ldlt().solve(atb);
    Eigen::Matrix2d hess;
    hess << 2 * q[0], q[1], q[1], 2 * q[2];
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> hs(hess, Eigen::EigenvaluesOnly);
    const double k2 = hs.eigenvalues()[0], k1 = hs.eigenvalues()[1];
    o[3] = static_cast<float>(k1);
    o[4] = static_cast<float>(k2);
    o[5] = static_cast<float>(0.5 * (k1 + k2));
    o[6] = static_cast<float>(k1 * k2);
    o[7] = static_cast<float>(k1 - k2 > 1e-9 ? (2 / M_PI) * std::atan((k1 + k2) / (k1 - k2)) : (k1 + k2 > 0 ? 1 : -1));
    o[8] = static_cast<float>(normal_sum / w);
  }
  if (!spin) return;
  float* o = out + radii.size() * kPerScale;
  std::fill(o, o + kSpin, 0.0f);
  const double r = radii.back();
  double total = 0;
  for (const auto& [d2, h] : sc.found) {
    const Vec3 p = (g.centroid[h] - c) / r;
    const double height = p.dot(n), radial = std::sqrt(std::max(0.0, p.squaredNorm() - height * height));
    const int br = std::min(kSpinRadial - 1, static_cast<int>(radial * kSpinRadial));
    const int bh = std::clamp(static_cast<int>((height + 1) * 0.5 * kSpinHeight), 0, kSpinHeight - 1);
    o[br * kSpinHeight + bh] += static_cast<float>(g.area[h]);
    total += g.area[h];
  }
  if (total > 0)
    for (int k = 0; k < kSpin; ++k) o[k] = static_cast<float>(o[k] / total);
}

}  // namespace

std::vector<std::string> feature_names(const FeatureOptions& o) {
  std::vector<std::string> names;
  const char* per[kPerScale] = {"pca.l2/l1", "pca.l3/l1",  "pca.l3/sum",       "curv.k1",      "curv.k2",
                                "curv.mean", "curv.gauss", "curv.shape-index", "normal.spread"};
  for (double s : o.scales) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "@%g", s);
    for (const char* p : per) names.push_back(std::string(p) + buf);
  }
  for (const char* p : {"sdf/sqrtA", "sdf/median", "sdf/max"}) names.emplace_back(p);
  for (const char* p : {"agd/sqrtA", "agd/min", "agd.rank"}) names.emplace_back(p);
  for (int d = 0; d < kDistanceBins; ++d)
    for (int a = 0; a < kAngleBins; ++a) names.push_back("gsc.d" + std::to_string(d) + ".a" + std::to_string(a));
  if (o.symmetry)
    for (const char* p : {"sym/sqrtA", "sym/max", "sym.normal"}) names.emplace_back(p);
  if (o.spin && !o.scales.empty()) {
    char at[32];
    std::snprintf(at, sizeof at, "@%g", *std::max_element(o.scales.begin(), o.scales.end()));
    for (int r = 0; r < kSpinRadial; ++r)
      for (int h = 0; h < kSpinHeight; ++h)
        names.push_back("spin.r" + std::to_string(r) + ".h" + std::to_string(h) + at);
  }
  return names;
}

FeatureMatrix face_features(const Surface& s, const FeatureOptions& o) { return face_features(s, face_graph(s), o); }

// One section (marked "---") per feature family, each filling its columns of X in the order
// feature_names() gives; keeping them in one function keeps that order in one place.
// NOLINTNEXTLINE(readability-function-size): see above.
FeatureMatrix face_features(const Surface& s, const FaceGraph& g, const FeatureOptions& o, SourceGeometry* geo) {
  const int nf = s.num_faces(), nv = s.num_vertices();
  if (geo) *geo = SourceGeometry{};
  FeatureMatrix X = FeatureMatrix::Zero(nf, feature_count(o));
  if (nf == 0) return X;
  const double sqrt_area = std::sqrt(std::max(g.total_area, 1e-300));
  std::vector<double> radii;
  for (double sc : o.scales) radii.push_back(sc * sqrt_area);
  std::sort(radii.begin(), radii.end());

  // --- PCA and curvature at every scale, and the spin image (the last columns).
  const int local = static_cast<int>(o.scales.size()) * kPerScale;
  const bool spin = o.spin && !radii.empty();
  tbb::enumerable_thread_specific<Scratch> scratch;
  tbb::parallel_for(0, nf, [&](int f) {
    std::vector<float> row(local + (spin ? kSpin : 0));
    local_features(g, f, radii, sqrt_area, spin, scratch.local(), row.data());
    for (int k = 0; k < local; ++k) X(f, k) = row[k];
    for (int k = 0; spin && k < kSpin; ++k) X(f, static_cast<int>(X.cols()) - kSpin + k) = row[local + k];
  });
  int col = local;

  // --- Shape diameter function.
  const std::vector<double> sdf = shape_diameter(s, g, o.sdf_rays, o.sdf_cone_degrees);
  {
    std::vector<double> sorted = sdf;
    std::nth_element(sorted.begin(), sorted.begin() + nf / 2, sorted.end());
    const double median = std::max(sorted[nf / 2], 1e-300);
    const double mx = std::max(*std::max_element(sdf.begin(), sdf.end()), 1e-300);
    for (int f = 0; f < nf; ++f) {
      X(f, col) = static_cast<float>(sdf[f] / sqrt_area);
      X(f, col + 1) = static_cast<float>(sdf[f] / median);
      X(f, col + 2) = static_cast<float>(sdf[f] / mx);
    }
    col += 3;
  }

  // --- Geodesic distances from farthest-point sources (heat method: fast, and ~1e-2 accuracy
  // is plenty for averages and coarse histograms). Prefactored Neumann solves: two
  // back-substitutions per source, each source on its own thread.
  const std::vector<int> sources = farthest_points(s, o.geodesic_sources);
  const int ns = static_cast<int>(sources.size());
  std::vector<std::vector<double>> dist(ns);
  {
    geodesic::HeatOptions ho;
    ho.dirichlet = false;
    const geodesic::HeatSolver solver(s, ho);
    tbb::parallel_for(0, ns, [&](int k) { dist[k] = solver.distance({sources[k]}); });
  }
  // Each source stands for the surface area of its geodesic Voronoi cell.
  std::vector<double> vertex_area(nv, 0.0);
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) vertex_area[s.faces[f][k]] += g.area[f] / 3.0;
  std::vector<double> cell(ns, 0.0);
  for (int v = 0; v < nv; ++v) {
    int best = -1;
    for (int k = 0; k < ns; ++k)
      if (std::isfinite(dist[k][v]) && (best < 0 || dist[k][v] < dist[best][v])) best = k;
    if (best >= 0) cell[best] += vertex_area[v];
  }
  if (geo) {
    geo->sources = ns;
    geo->ring.assign(static_cast<std::size_t>(nf) * ns, SourceGeometry::kNoRing);
    geo->cell.assign(nf, -1);
  }
  std::vector<double> agd(nf, 0.0);
  tbb::parallel_for(0, nf, [&](int f) {
    double wsum = 0, dsum = 0, nearest = std::numeric_limits<double>::infinity();
    float hist[kDistanceBins * kAngleBins] = {};
    const Tri& t = s.faces[f];
    for (int k = 0; k < ns; ++k) {
      const double d = (dist[k][t[0]] + dist[k][t[1]] + dist[k][t[2]]) / 3.0;
      if (!std::isfinite(d) || cell[k] <= 0) continue;
      wsum += cell[k];
      dsum += cell[k] * d;
      const double dn = d / sqrt_area;
      int db = 0;
      while (db < kDistanceBins - 1 && dn > kDistanceEdges[db]) ++db;
      if (geo) {
        geo->ring[static_cast<std::size_t>(f) * ns + k] = static_cast<std::uint8_t>(db);
        if (d < nearest) {
          nearest = d;
          geo->cell[f] = k;
        }
      }
      const Vec3 to = s.vertices[sources[k]] - g.centroid[f];
      const double len = to.norm();
      const double cosine = len > 0 ? g.normal[f].dot(to) / len : 0.0;
      const int ab = cosine < -1.0 / 3 ? 0 : cosine < 1.0 / 3 ? 1 : 2;
      hist[db * kAngleBins + ab] += static_cast<float>(cell[k]);
    }
    agd[f] = wsum > 0 ? dsum / wsum : 0.0;
    for (int b = 0; b < kDistanceBins * kAngleBins; ++b)
      X(f, col + 3 + b) = wsum > 0 ? static_cast<float>(hist[b] / wsum) : 0.0f;
  });
  {
    std::vector<std::pair<double, int>> order(nf);
    for (int f = 0; f < nf; ++f) order[f] = {agd[f], f};
    std::sort(order.begin(), order.end());
    const double mn = std::max(order.front().first, 1e-300);
    for (int r = 0; r < nf; ++r) {
      const int f = order[r].second;
      X(f, col) = static_cast<float>(agd[f] / sqrt_area);
      X(f, col + 1) = static_cast<float>(agd[f] / mn);
      X(f, col + 2) = nf > 1 ? static_cast<float>(r) / (nf - 1) : 0.0f;
    }
    col += 3 + kDistanceBins * kAngleBins;
  }

  // --- Reflective symmetry: how far each face lies from the mirror plane, and how its normal
  // turns to the plane's. Zero when no plane mirrors even half the surface (cost >= 0.5; no PSB
  // mesh does: the least symmetric, hands and octopuses, cost 0.09-0.47): a plane then means
  // nothing and would only depend on how the mesh is turned.
  if (o.symmetry) {
    const SymmetryPlane plane = reflective_symmetry(s, g);
    if (plane.cost >= 0.5) return X;
    std::vector<double> off(nf);
    double mx = 1e-300;
    for (int f = 0; f < nf; ++f) mx = std::max(mx, off[f] = std::abs(plane.normal.dot(g.centroid[f]) - plane.offset));
    for (int f = 0; f < nf; ++f) {
      X(f, col) = static_cast<float>(off[f] / sqrt_area);
      X(f, col + 1) = static_cast<float>(off[f] / mx);
      X(f, col + 2) = static_cast<float>(std::abs(plane.normal.dot(g.normal[f])));
    }
    col += 3;
  }
  return X;
}

}  // namespace graft::label
