#include "core/select/ellipsoid.hpp"

#include <nlopt.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/mesh/topology.hpp"
#include "core/util/error.hpp"

namespace graft::select {

const char* to_string(Energy e) { return e == Energy::Code ? "code" : "paper"; }

Energy parse_energy(const std::string& name) {
  if (name == "code") return Energy::Code;
  if (name == "paper") return Energy::Paper;
  throw InputError("unknown energy reading '" + name + "' (use code or paper)");
}

double Ellipsoid::q(const double* d, long stride) const {
  double sum = 0.0;
  for (int i = 0; i < dims(); ++i) {
    const double x = d[i * stride];
    if (!std::isfinite(axes[i]) || !std::isfinite(x)) continue;
    const double t = (x - center[i]) / axes[i];
    sum += t * t;
  }
  return sum;
}

Ellipsoid hypersphere(const Eigen::MatrixXd& descriptor, const std::vector<int>& selection) {
  if (selection.empty()) throw InputError("the selection is empty: paint at least one vertex");
  const int dims = static_cast<int>(descriptor.cols());
  for (int v : selection) {
    if (v < 0 || v >= descriptor.rows()) {
      throw InputError("selected vertex " + std::to_string(v) + " does not exist (the mesh has " +
                       std::to_string(descriptor.rows()) + " vertices)");
    }
  }
  Ellipsoid e;
  e.center = Eigen::VectorXd::Zero(dims);
  e.axes = Eigen::VectorXd::Constant(dims, std::numeric_limits<double>::infinity());
  std::vector<char> used(dims, 1);
  for (int i = 0; i < dims; ++i) {
    for (int v : selection) {
      if (!std::isfinite(descriptor(v, i))) {
        used[i] = 0;
        break;
      }
      e.center[i] += descriptor(v, i);
    }
    e.center[i] = used[i] ? e.center[i] / selection.size() : 0.0;
  }
  if (std::none_of(used.begin(), used.end(), [](char u) { return u; })) {
    throw InputError("no label is reachable from the whole selection (is the mesh labeled?)");
  }
  double r = 0.0;
  for (int v : selection) {
    double s = 0.0;
    for (int i = 0; i < dims; ++i) {
      if (used[i]) s += (descriptor(v, i) - e.center[i]) * (descriptor(v, i) - e.center[i]);
    }
    r = std::max(r, std::sqrt(s));
  }
  for (int i = 0; i < dims; ++i) {
    if (used[i]) e.axes[i] = r;
  }
  return e;
}

namespace {

struct Problem {
  Eigen::MatrixXd sq;        // (d_i(s) - p_i)^2 for s in S_hat (rows) and the fitted dimensions
  int positives = 0;         // the first `positives` rows are S, the rest its k-ring
  Energy energy = Energy::Code;
  int evaluations = 0;
  Eigen::VectorXd inv2;      // scratch: 1 / a_i^2
  Eigen::VectorXd q;         // scratch

  double operator()(const std::vector<double>& a) {
    ++evaluations;
    for (int i = 0; i < inv2.size(); ++i) inv2[i] = 1.0 / (a[i] * a[i]);
    q.noalias() = sq * inv2;
    double e = 0.0;
    for (int s = 0; s < q.size(); ++s) {
      const bool inside = q[s] < 1.0;
      const bool positive = s < positives;
      const bool correct = inside == positive;
      if (correct == (energy == Energy::Paper)) {
        const double t = std::sqrt(q[s]) - 1.0;
        e += t * t;
      }
    }
    return e;
  }
};

double objective(unsigned n, const double* x, double* grad, void* data) {
  (void)grad;  // COBYLA is derivative-free
  return (*static_cast<Problem*>(data))(std::vector<double>(x, x + n));
}

}  // namespace

Ellipsoid fit_ellipsoid(const Mesh& mesh, const Eigen::MatrixXd& descriptor, const std::vector<int>& selection,
                        const FitOptions& options) {
  Ellipsoid e = hypersphere(descriptor, selection);
  if (descriptor.rows() != mesh.num_vertices()) {
    throw InputError("the descriptor has " + std::to_string(descriptor.rows()) + " rows for a mesh of " +
                     std::to_string(mesh.num_vertices()) + " vertices");
  }
  std::vector<int> dims;
  for (int i = 0; i < e.dims(); ++i) {
    if (std::isfinite(e.axes[i])) dims.push_back(i);
  }
  std::vector<int> rows = selection;
  const std::vector<int> ring = k_ring(mesh, selection, options.k_ring);
  // Ring vertices with an infinite fitted dimension cannot be placed; they are left out.
  for (int v : ring) {
    bool finite = true;
    for (int i : dims) finite = finite && std::isfinite(descriptor(v, i));
    if (finite) rows.push_back(v);
  }
  Problem problem;
  problem.energy = options.energy;
  problem.positives = static_cast<int>(selection.size());
  problem.sq.resize(static_cast<long>(rows.size()), static_cast<long>(dims.size()));
  for (std::size_t r = 0; r < rows.size(); ++r) {
    for (std::size_t k = 0; k < dims.size(); ++k) {
      const double t = descriptor(rows[r], dims[k]) - e.center[dims[k]];
      problem.sq(static_cast<long>(r), static_cast<long>(k)) = t * t;
    }
  }
  problem.inv2.resize(static_cast<long>(dims.size()));
  const double r0 = std::max(e.axes[dims[0]], options.min_axis);
  std::vector<double> a(dims.size(), r0);
  if (ring.empty() && options.energy == Energy::Code) {
    // Nothing to separate from (the selection covers its component): the hypersphere stands.
    e.axes = e.axes.cwiseMax(options.min_axis);
    return e;
  }
  nlopt::opt opt(nlopt::LN_COBYLA, static_cast<unsigned>(dims.size()));
  opt.set_lower_bounds(std::vector<double>(dims.size(), options.min_axis));
  opt.set_upper_bounds(std::vector<double>(dims.size(), std::max(4.0 * r0, 10 * options.min_axis)));
  opt.set_min_objective(objective, &problem);
  opt.set_xtol_rel(options.xtol_rel);
  opt.set_maxeval(options.max_evaluations);
  opt.set_initial_step(std::vector<double>(dims.size(), 0.25 * r0));
  double best = problem(a);
  try {
    opt.optimize(a, best);
  } catch (const std::exception&) {
    // nlopt throws on roundoff-limited stops; `a` then holds the best point found.
  }
  for (std::size_t k = 0; k < dims.size(); ++k) e.axes[dims[k]] = a[k];
  e.evaluations = problem.evaluations;
  e.energy = problem(a);
  return e;
}

}  // namespace graft::select
