// The heat method (Crane, Weischedel and Wardetzky 2013), multi-source.
//
// Not CGAL's Heat_method_3: for a large source set it returns min over sources of
// |phi(v) - phi(s)|, which collapses far values (PLATFORM.md). Here the last Poisson solve holds
// the whole source set at 0 (Dirichlet), so a region's interior, where the normalized gradient is
// meaningless, does not leak into the result. Everything runs on an intrinsic Delaunay
// triangulation so that obtuse or sliver triangles do not produce negative cotan weights.
#include <Eigen/OrderingMethods>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/geodesic/geodesic.hpp"
#include "core/geodesic/intrinsic_triangulation.hpp"
#include "core/geodesic/mesh_topology.hpp"

namespace graft::geodesic {

namespace {
using SpMat = Eigen::SparseMatrix<double>;
}  // namespace

struct HeatSolver::Impl {
  // One intrinsic triangle, laid out in its own plane. (A member, not in the anonymous namespace:
  // a unity build includes this file, and GCC flags a type of an included file's anonymous
  // namespace inside a class with external linkage, -Wsubobject-linkage.)
  struct FaceGeometry {
    std::array<int, 3> v;
    std::array<double, 3> cot;         // cotangent of the angle at each corner
    std::array<Eigen::Vector2d, 3> p;  // corner positions
    std::array<Eigen::Vector2d, 3> g;  // gradient of the hat function of each corner
  };

  int n = 0;
  HeatOptions options;
  detail::Components components;
  std::vector<FaceGeometry> faces;
  Eigen::VectorXd mass;  // lumped (a third of the incident intrinsic areas)
  Eigen::VectorXd laplace_diagonal;
  SpMat laplace_permuted;                // P L P^T, P a fill-reducing ordering of L
  Eigen::VectorXi permuted_index;        // vertex v sits at permuted_index[v]
  Eigen::SimplicialLDLT<SpMat> heat;     // M + t L
  Eigen::SimplicialLDLT<SpMat> neumann;  // L + eps M, for options.dirichlet == false
  int flips = 0;

  Impl(const Surface& surface, HeatOptions opts);
  std::vector<double> solve(const std::vector<int>& sources) const;
};

HeatSolver::Impl::Impl(const Surface& surface, HeatOptions opts) : n(surface.num_vertices()), options(opts) {
  detail::validate_faces(surface);
  const detail::FaceAdjacency adjacency = detail::build_face_adjacency(surface);
  components = detail::connected_components(surface, adjacency);

  double edge_sum = 0.0;
  long long edge_count = 0;
  for (int f = 0; f < surface.num_faces(); ++f) {
    if (!adjacency.usable[f]) continue;
    for (int k = 0; k < 3; ++k) {
      edge_sum += (surface.vertices[surface.faces[f][(k + 1) % 3]] - surface.vertices[surface.faces[f][k]]).norm();
      ++edge_count;
    }
  }
  const double h = edge_count > 0 ? edge_sum / static_cast<double>(edge_count) : 1.0;
  const double t = options.time_factor * h * h;

  detail::IntrinsicTriangulation tri(surface, adjacency);
  if (options.intrinsic_delaunay) tri.make_delaunay();
  flips = tri.flips;

  mass = Eigen::VectorXd::Zero(n);
  std::vector<Eigen::Triplet<double>> entries;
  entries.reserve(12 * tri.faces.size());
  faces.reserve(tri.faces.size());
  for (const auto& face : tri.faces) {
    const double l0 = face.len[0], l1 = face.len[1], l2 = face.len[2];
    const double area2 = detail::twice_area(l0, l1, l2);
    if (!(area2 > 1e-14 * std::max({l0 * l0, l1 * l1, l2 * l2}))) continue;  // no area, no say
    FaceGeometry fg;
    fg.v = face.v;
    const double x2 = (l2 * l2 - l1 * l1 + l0 * l0) / (2.0 * l0);
    fg.p = {Eigen::Vector2d(0, 0), Eigen::Vector2d(l0, 0), Eigen::Vector2d(x2, area2 / l0)};
    for (int c = 0; c < 3; ++c) {
      const Eigen::Vector2d e1 = fg.p[(c + 1) % 3] - fg.p[c], e2 = fg.p[(c + 2) % 3] - fg.p[c];
      fg.cot[c] = e1.dot(e2) / area2;
      const Eigen::Vector2d opposite = fg.p[(c + 2) % 3] - fg.p[(c + 1) % 3];  // counter-clockwise
      fg.g[c] = Eigen::Vector2d(-opposite.y(), opposite.x()) / area2;
    }
    for (int c = 0; c < 3; ++c) {
      const int i = fg.v[(c + 1) % 3], j = fg.v[(c + 2) % 3];  // the edge opposite corner c
      const double w = 0.5 * fg.cot[c];
      entries.emplace_back(i, j, -w);
      entries.emplace_back(j, i, -w);
      entries.emplace_back(i, i, w);
      entries.emplace_back(j, j, w);
      mass[fg.v[c]] += area2 / 6.0;
    }
    faces.push_back(fg);
  }
  SpMat laplace(n, n);
  laplace.setFromTriplets(entries.begin(), entries.end());
  laplace_diagonal = laplace.diagonal();

  // A vertex on no face with area keeps an identity row so that the factorizations exist.
  SpMat pad(n, n);
  for (int v = 0; v < n; ++v)
    if (!(mass[v] > 0.0)) pad.insert(v, v) = 1.0;
  heat.compute(SpMat(mass.asDiagonal()) * 1.0 + t * laplace + pad);

  Eigen::AMDOrdering<int> amd;
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> perm;
  amd(laplace, perm);
  // As in Eigen's own Cholesky: the ordering returns P^-1, the matrix used is P L P^T.
  const Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> p = perm.inverse();
  permuted_index = p.indices();
  std::vector<Eigen::Triplet<double>> moved;
  moved.reserve(laplace.nonZeros());
  for (int col = 0; col < n; ++col)
    for (SpMat::InnerIterator it(laplace, col); it; ++it)
      moved.emplace_back(permuted_index[it.row()], permuted_index[col], it.value());
  laplace_permuted.resize(n, n);
  laplace_permuted.setFromTriplets(moved.begin(), moved.end());  // sorted within columns
  if (!options.dirichlet) {
    const double mean_mass = mass.sum() / std::max(1, n);
    neumann.compute(laplace + 1e-8 / std::max(t, 1e-300) * SpMat(mass.asDiagonal()) + pad * mean_mass);
  }
}

std::vector<double> HeatSolver::Impl::solve(const std::vector<int>& sources) const {
  detail::validate_sources(sources, n);
  std::vector<double> dist(n, kInf);
  if (sources.empty()) return dist;
  std::vector<char> is_source(n, 0), reached(std::max(1, components.count), 0);
  for (int s : sources) {
    is_source[s] = 1;
    if (components.id[s] >= 0) reached[components.id[s]] = 1;
  }

  // 1. Heat flow for time t from the source set.
  Eigen::VectorXd u0 = Eigen::VectorXd::Zero(n);
  for (int s : sources) u0[s] = mass[s] > 0.0 ? mass[s] : 1.0;
  const Eigen::VectorXd u = heat.solve(u0);

  // 2. The unit field pointing away from the sources, and its integrated divergence.
  Eigen::VectorXd divergence = Eigen::VectorXd::Zero(n);
  for (const FaceGeometry& fg : faces) {
    Eigen::Vector2d grad = u[fg.v[0]] * fg.g[0] + u[fg.v[1]] * fg.g[1] + u[fg.v[2]] * fg.g[2];
    const double norm = grad.norm();
    if (!(norm > 0.0)) continue;
    const Eigen::Vector2d X = -grad / norm;
    for (int c = 0; c < 3; ++c) {
      const Eigen::Vector2d e1 = fg.p[(c + 1) % 3] - fg.p[c], e2 = fg.p[(c + 2) % 3] - fg.p[c];
      divergence[fg.v[c]] += 0.5 * (fg.cot[(c + 2) % 3] * e1.dot(X) + fg.cot[(c + 1) % 3] * e2.dot(X));
    }
  }

  // 3. Poisson: L phi = -div X.
  if (!options.dirichlet) {
    const Eigen::VectorXd phi = neumann.solve(-divergence);
    std::vector<double> shift(std::max(1, components.count), 0.0), count(shift.size(), 0.0);
    for (int s : sources)
      if (components.id[s] >= 0) {
        shift[components.id[s]] += phi[s];
        count[components.id[s]] += 1.0;
      }
    for (int v = 0; v < n; ++v) {
      const int c = components.id[v];
      if (is_source[v])
        dist[v] = 0.0;
      else if (c >= 0 && reached[c] && std::isfinite(phi[v]))
        dist[v] = std::max(0.0, phi[v] - shift[c] / count[c]);
    }
    return dist;
  }
  // Dirichlet: solve on the free vertices (reached, not a source, with area) only. The
  // fill-reducing ordering was computed once; restricting it keeps it good.
  std::vector<int> free_of_permuted(n, -1), vertex_of_free;
  vertex_of_free.reserve(n);
  {
    std::vector<int> vertex_of_permuted(n);
    for (int v = 0; v < n; ++v) vertex_of_permuted[permuted_index[v]] = v;
    for (int q = 0; q < n; ++q) {
      const int v = vertex_of_permuted[q];
      const int c = components.id[v];
      if (c >= 0 && reached[c] && !is_source[v] && laplace_diagonal[v] > 0.0) {
        free_of_permuted[q] = static_cast<int>(vertex_of_free.size());
        vertex_of_free.push_back(v);
      }
    }
  }
  for (int s : sources) dist[s] = 0.0;
  const int m = static_cast<int>(vertex_of_free.size());
  if (m == 0) return dist;
  SpMat reduced(m, m);
  reduced.reserve(laplace_permuted.nonZeros());
  for (int q = 0; q < n; ++q) {
    const int col = free_of_permuted[q];
    if (col < 0) continue;
    reduced.startVec(col);
    for (SpMat::InnerIterator it(laplace_permuted, q); it; ++it) {
      const int row = free_of_permuted[it.row()];
      if (row >= col) reduced.insertBack(row, col) = it.value();
    }
  }
  reduced.finalize();
  Eigen::VectorXd rhs(m);
  for (int i = 0; i < m; ++i) rhs[i] = -divergence[vertex_of_free[i]];
  Eigen::SimplicialLDLT<SpMat, Eigen::Lower, Eigen::NaturalOrdering<int>> poisson(reduced);
  if (poisson.info() != Eigen::Success) return dist;
  const Eigen::VectorXd phi = poisson.solve(rhs);
  for (int i = 0; i < m; ++i)
    if (std::isfinite(phi[i])) dist[vertex_of_free[i]] = std::max(0.0, phi[i]);
  return dist;
}

HeatSolver::HeatSolver(const Surface& surface, HeatOptions options)
    : impl_(std::make_unique<const Impl>(surface, options)) {}
HeatSolver::~HeatSolver() = default;
HeatSolver::HeatSolver(HeatSolver&&) noexcept = default;
HeatSolver& HeatSolver::operator=(HeatSolver&&) noexcept = default;

std::vector<double> HeatSolver::distance(const std::vector<int>& sources) const { return impl_->solve(sources); }
int HeatSolver::flips() const { return impl_->flips; }

}  // namespace graft::geodesic
