#pragma once
// Multi-source geodesic distances on a triangle surface: the distance from every vertex to the
// NEAREST source vertex, measured along the surface.
//
// Semantics shared by every solver here:
//   - exactly 0 at the sources;
//   - +infinity where no source can be reached (another connected component, an isolated vertex,
//     an empty source set);
//   - an out-of-range source index or a face with an out-of-range vertex throws graft::InputError;
//   - boundaries, holes, several components and degenerate (zero-area) faces are accepted.
//
// Solvers precompute once per mesh in the constructor and answer many source sets; distance() is
// const and thread-safe, so a caller may run one label per thread on the same solver.
#include <memory>
#include <vector>

#include "core/mesh/surface.hpp"

namespace graft::geodesic {

enum class Method {
  Exact,      // our window propagation (ExactSolver): the exact polyhedral distance
  Heat,       // the heat method (HeatSolver): fast, approximate (its error against Exact:
              // docs/DESCRIPTOR.md, tests/geodesic_heat_test.cpp)
  ExactCgal,  // CGAL's Surface_mesh_shortest_path (ExactReferenceSolver): slow reference
};

// Exact polyhedral geodesics by window propagation (Chen-Han / Xin-Wang style: windows carry an
// unfolded source, are pruned against the best vertex distances found so far, and saddle or
// boundary vertices become pseudo-sources). No such solver is packaged in Debian 12 (CGAL's is
// correct but slower on many sources: `graft bench --filter geodesic`), hence our own.
class ExactSolver {
 public:
  explicit ExactSolver(const Surface& surface);
  ~ExactSolver();
  ExactSolver(ExactSolver&&) noexcept;
  ExactSolver& operator=(ExactSolver&&) noexcept;

  std::vector<double> distance(const std::vector<int>& sources) const;

  // Windows propagated by the last distance() call on this thread (for benchmarks and tests).
  static long long last_window_count();

  struct Impl;

 private:
  std::unique_ptr<const Impl> impl_;
};

struct HeatOptions {
  double time_factor = 1.0;        // heat time t = time_factor * h^2, h = mean edge length
  bool intrinsic_delaunay = true;  // flip edges to an intrinsic Delaunay triangulation first
  bool dirichlet = true;           // last Poisson solve holds the whole source set at 0; costs one
                                   // numeric factorization per source set (symbolic work is done
                                   // once). false: prefactored Neumann solve, shifted so the
                                   // sources' mean is 0 (two back-substitutions, less accurate)
};

// The heat method (Crane, Weischedel and Wardetzky 2013) on the cotan Laplacian of an intrinsic
// Delaunay triangulation. Heat step prefactored in the constructor.
class HeatSolver {
 public:
  explicit HeatSolver(const Surface& surface, HeatOptions options = {});
  ~HeatSolver();
  HeatSolver(HeatSolver&&) noexcept;
  HeatSolver& operator=(HeatSolver&&) noexcept;

  std::vector<double> distance(const std::vector<int>& sources) const;

  int flips() const;  // intrinsic edge flips done by the constructor

  struct Impl;

 private:
  std::unique_ptr<const Impl> impl_;
};

// CGAL's exact Surface_mesh_shortest_path, kept as the reference our ExactSolver is checked
// against. Isolated vertices and source-less components are handled here (CGAL would crash or
// return 0). Slow: use it in tests and benchmarks.
class ExactReferenceSolver {
 public:
  explicit ExactReferenceSolver(const Surface& surface);
  ~ExactReferenceSolver();
  ExactReferenceSolver(ExactReferenceSolver&&) noexcept;
  ExactReferenceSolver& operator=(ExactReferenceSolver&&) noexcept;

  std::vector<double> distance(const std::vector<int>& sources) const;

  struct Impl;

 private:
  std::unique_ptr<const Impl> impl_;
};

// One-off convenience: builds the solver and answers one source set.
std::vector<double> distance(const Surface& surface, const std::vector<int>& sources, Method method);

}  // namespace graft::geodesic
