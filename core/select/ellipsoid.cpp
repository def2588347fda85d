#include "core/select/ellipsoid.hpp"

#include <nlopt.hpp>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/mesh/topology.hpp"
#include "core/util/error.hpp"

namespace graft::select {

const char* to_string(Energy e) {
  switch (e) {
    case Energy::Code:
      return "code";
    case Energy::Paper:
      return "paper";
    case Energy::Balanced:
      return "balanced";
  }
  return "?";
}

Energy parse_energy(const std::string& name) {
  if (name == "code") return Energy::Code;
  if (name == "paper") return Energy::Paper;
  if (name == "balanced") return Energy::Balanced;
  throw InputError("unknown energy '" + name + "' (use balanced, code or paper)");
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

// Code and Paper readings: the author's parametrization (linear axes, center fixed at the mean).
struct Problem {
  Eigen::MatrixXd sq;  // (d_i(s) - p_i)^2 for s in S_hat (rows) and the fitted dimensions
  int positives = 0;   // the first `positives` rows are S, the rest its k-ring
  Energy energy = Energy::Code;
  int evaluations = 0;
  Eigen::VectorXd inv2;  // scratch: 1 / a_i^2
  Eigen::VectorXd q;     // scratch

  double operator()(const double* a) {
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
  (void)n;
  (void)grad;  // COBYLA is derivative-free
  return (*static_cast<Problem*>(data))(x);
}

// Balanced: x = [log(a_k / r0) for each fitted dimension, then (p_k - p0_k) / r0 if the center
// is fitted]. Rows hold raw descriptors so that the center can move.
struct BalancedProblem {
  Eigen::MatrixXd d;   // rows x fitted dimensions
  Eigen::VectorXd w;   // per-row weight, each class summing to 1
  Eigen::VectorXd p0;  // the hypersphere's center
  int positives = 0;
  double r0 = 1.0, margin = 0.1, growth = 0.01;
  bool fit_center = true;
  int evaluations = 0;
  Eigen::VectorXd a, p;  // scratch
  Eigen::ArrayXd q;      // scratch

  void decode(const double* x) {
    const long n = d.cols();
    for (long k = 0; k < n; ++k) {
      a[k] = r0 * std::exp(x[k]);
      p[k] = fit_center ? p0[k] + r0 * x[n + k] : p0[k];
    }
  }
  double operator()(const double* x) {
    ++evaluations;
    decode(x);
    return energy_of(a, p);
  }
  double energy_of(const Eigen::VectorXd& axes, const Eigen::VectorXd& center) {
    q.setZero(d.rows());
    double log_sum = 0.0;
    for (long k = 0; k < d.cols(); ++k) {
      q += (d.col(k).array() - center[k]).square() * (1.0 / (axes[k] * axes[k]));
      log_sum += std::log(axes[k] / r0);
    }
    double e = 0.0;
    const double in = 1.0 - margin, out = 1.0 + margin;
    for (long s = 0; s < q.size(); ++s) {
      const double r = std::sqrt(q[s]);
      const double t = s < positives ? r - in : out - r;
      if (t > 0) e += w[s] * t * t;
    }
    return e - growth * log_sum / static_cast<double>(d.cols());
  }
};

// Balanced with the center fixed (the default): rows hold squared centered descriptors as
// floats, so q is one matrix-vector product per evaluation.
struct FixedCenterProblem {
  Eigen::MatrixXf sq;  // rows x fitted dimensions: (d - p)^2
  Eigen::ArrayXf w;    // per-row weight
  int positives = 0;
  double r0 = 1.0, margin = 0.9;
  int evaluations = 0;
  Eigen::VectorXf inv2, q;  // scratch

  // The hinge energy of per-row q values.
  double hinge(const Eigen::VectorXf& qv) const {
    const float in = static_cast<float>(1.0 - margin), out = static_cast<float>(1.0 + margin);
    const long n = qv.size();
    const auto r = qv.array().sqrt();
    const float pos = ((r.head(positives) - in).max(0.0f).square() * w.head(positives)).sum();
    const float neg = ((out - r.tail(n - positives)).max(0.0f).square() * w.tail(n - positives)).sum();
    return static_cast<double>(pos) + static_cast<double>(neg);
  }
  double operator()(const double* x) {
    ++evaluations;
    for (long k = 0; k < inv2.size(); ++k) inv2[k] = static_cast<float>(std::exp(-2.0 * x[k]) / (r0 * r0));
    q.noalias() = sq * inv2;
    return hinge(q);
  }
  // Coordinate sweeps: each axis in turn set to the best value of a grid of log axes, the others
  // fixed (q updated by one column per candidate). Ties go to the larger axis: a dimension that
  // does not separate the classes should constrain as little as possible.
  void sweep(std::vector<double>& x, double lo, const std::vector<double>& hi, double step, int sweeps) {
    const long nd = sq.cols();
    for (long k = 0; k < nd; ++k) inv2[k] = static_cast<float>(std::exp(-2.0 * x[k]) / (r0 * r0));
    q.noalias() = sq * inv2;
    Eigen::VectorXf base(q.size()), trial(q.size());
    for (int s = 0; s < sweeps; ++s) {
      for (long k = 0; k < nd; ++k) {
        base = q - sq.col(k) * inv2[k];
        double best = std::numeric_limits<double>::infinity(), best_x = x[k];
        for (double v = hi[static_cast<std::size_t>(k)]; v >= lo - 1e-9; v -= step) {
          const float c = static_cast<float>(std::exp(-2.0 * v) / (r0 * r0));
          trial = base + sq.col(k) * c;
          const double e = hinge(trial);
          if (e < best - 1e-12) {
            best = e;
            best_x = v;
          }
        }
        x[k] = best_x;
        inv2[k] = static_cast<float>(std::exp(-2.0 * best_x) / (r0 * r0));
        q = base + sq.col(k) * inv2[k];
      }
    }
  }
};

double fixed_center_objective(unsigned n, const double* x, double* grad, void* data) {
  (void)n;
  (void)grad;
  return (*static_cast<FixedCenterProblem*>(data))(x);
}

double balanced_objective(unsigned n, const double* x, double* grad, void* data) {
  (void)n;
  (void)grad;
  return (*static_cast<BalancedProblem*>(data))(x);
}

// A third of the incident faces' areas, for the listed vertices only (the fit touches a few).
std::vector<double> vertex_areas_of(const Mesh& mesh, const std::vector<int>& vertices) {
  const TriMesh& tri = mesh.tri();
  std::vector<double> area(vertices.size(), 0.0);
  for (std::size_t i = 0; i < vertices.size(); ++i) {
    for (auto fh : tri.vf_range(TriMesh::VertexHandle(vertices[i]))) area[i] += tri.calc_face_area(fh) / 3.0;
  }
  return area;
}

double run_cobyla(nlopt::opt& opt, std::vector<double>& x) {
  double best = 0.0;
  try {
    opt.optimize(x, best);
  } catch (const std::exception&) {
    // nlopt throws on roundoff-limited stops; `x` then holds the best point found.
  }
  return best;
}

}  // namespace

double balanced_energy(const Eigen::MatrixXd& d, const Eigen::VectorXd& w, int positives, const Eigen::VectorXd& p,
                       const Eigen::VectorXd& a, double margin, double growth, double r0) {
  BalancedProblem b;
  b.d = d;
  b.w = w;
  b.positives = positives;
  b.margin = margin;
  b.growth = growth;
  b.r0 = r0;
  return b.energy_of(a, p);
}

// The fit's steps (the ring, the rows and their weights, COBYLA, the axes), marked below, share the
// sampled rows and their area weights.
// NOLINTNEXTLINE(readability-function-size): see above.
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
  const long nd = static_cast<long>(dims.size());
  std::vector<int> rows = selection;
  const std::vector<int> ring = k_ring(mesh, selection, options.k_ring);
  // Ring vertices with an infinite fitted dimension cannot be placed; they are left out.
  for (int v : ring) {
    bool finite = true;
    for (int i : dims) finite = finite && std::isfinite(descriptor(v, i));
    if (finite) rows.push_back(v);
  }
  const int positives = static_cast<int>(selection.size());
  const double r0 = std::max(e.axes[dims[0]], options.min_axis);
  if (static_cast<int>(rows.size()) == positives && options.energy != Energy::Paper) {
    // Nothing to separate from (the selection covers its component): the hypersphere stands.
    e.axes = e.axes.cwiseMax(options.min_axis);
    return e;
  }

  if (options.energy == Energy::Balanced) {
    BalancedProblem b;
    b.positives = positives;
    b.r0 = r0;
    b.margin = options.margin;
    b.growth = options.growth;
    b.fit_center = options.fit_center;
    // Area weights, each class summing to 1: the fit is independent of the mesh's resolution and
    // of how many ring vertices there are per selected vertex. A class with more rows than
    // max_rows_per_class keeps every k-th row, which carries the area of the k rows it stands for.
    const std::vector<double> area = vertex_areas_of(mesh, rows);
    std::vector<int> kept;
    std::vector<double> weight;
    int kept_positives = 0;
    for (int cls = 0; cls < 2; ++cls) {
      const int begin = cls == 0 ? 0 : positives, end = cls == 0 ? positives : static_cast<int>(rows.size());
      const int count = end - begin;
      const int cap = options.max_rows_per_class;
      const int stride = cap > 0 && count > cap ? (count + cap - 1) / cap : 1;
      double total = 0.0;
      for (int r = begin; r < end; ++r) total += area[r];
      for (int r = begin; r < end; r += stride) {
        double w = 0.0;
        for (int j = r; j < std::min(end, r + stride); ++j) w += area[j];
        kept.push_back(rows[r]);
        weight.push_back(total > 0 ? w / total : 0.0);
      }
      if (cls == 0) kept_positives = static_cast<int>(kept.size());
    }
    b.positives = kept_positives;
    b.d.resize(static_cast<long>(kept.size()), nd);
    b.w = Eigen::Map<const Eigen::VectorXd>(weight.data(), static_cast<long>(weight.size()));
    b.p0.resize(nd);
    for (long k = 0; k < nd; ++k) {
      b.p0[k] = e.center[dims[k]];
      for (std::size_t r = 0; r < kept.size(); ++r) b.d(static_cast<long>(r), k) = descriptor(kept[r], dims[k]);
    }
    b.a.resize(nd);
    b.p.resize(nd);
    if (!options.fit_center && options.growth == 0.0) {
      FixedCenterProblem f;
      f.positives = b.positives;
      f.r0 = r0;
      f.margin = options.margin;
      f.w = b.w.cast<float>().array();
      f.sq = (b.d.rowwise() - b.p0.transpose()).array().square().matrix().cast<float>();
      f.inv2.resize(nd);
      const double lo = std::log(options.min_axis / r0);
      std::vector<double> hi(static_cast<std::size_t>(nd), std::log(std::max(options.max_axis_factor, 1.0)));
      if (options.extent_prior > 0.0) {
        // The prior on the axes (docs/RETRIEVAL.md): no axis beyond `extent_prior` times the
        // spread of the painting and its ring in that dimension (plus `extent_floor`), so that a
        // dimension flat over both still constrains the answer instead of growing to its bound.
        for (long k = 0; k < nd; ++k) {
          const double spread = std::sqrt(static_cast<double>(f.sq.col(k).maxCoeff()));
          const double cap = options.extent_prior * spread + options.extent_floor;
          hi[static_cast<std::size_t>(k)] =
              std::max(lo, std::min(hi[static_cast<std::size_t>(k)], std::log(std::max(cap, 1e-300) / r0)));
        }
      }
      std::vector<double> x(static_cast<std::size_t>(nd), 0.0);
      for (long k = 0; k < nd; ++k) x[static_cast<std::size_t>(k)] = std::min(0.0, hi[static_cast<std::size_t>(k)]);
      if (options.start_sweeps > 0) f.sweep(x, lo, hi, options.start_grid, options.start_sweeps);
      const double step = options.start_sweeps > 0 ? options.polish_step : 0.5;
      nlopt::opt opt(nlopt::LN_COBYLA, static_cast<unsigned>(nd));
      opt.set_lower_bounds(std::vector<double>(nd, lo));
      opt.set_upper_bounds(hi);
      opt.set_min_objective(fixed_center_objective, &f);
      const bool swept = options.start_sweeps > 0;
      opt.set_xtol_abs(std::vector<double>(nd, swept ? options.polish_xtol : options.xtol_log));
      opt.set_ftol_rel(options.ftol_rel);
      opt.set_maxeval(swept ? options.polish_evaluations : options.max_evaluations);
      opt.set_initial_step(std::vector<double>(nd, step));  // NLopt keeps the simplex inside the bounds
      run_cobyla(opt, x);
      b.decode(x.data());
      for (long k = 0; k < nd; ++k) {
        e.axes[dims[k]] = b.a[k];
        e.center[dims[k]] = b.p[k];
      }
      e.evaluations = f.evaluations;
      e.energy = b.energy_of(b.a, b.p);
      return e;
    }
    const unsigned n = static_cast<unsigned>(options.fit_center ? 2 * nd : nd);
    std::vector<double> lo(n), hi(n), step(n), x(n, 0.0);
    for (long k = 0; k < nd; ++k) {
      lo[k] = std::log(options.min_axis / r0);
      hi[k] = std::log(std::max(options.max_axis_factor, 1.0));
      step[k] = 0.5;
      if (options.fit_center) {
        lo[nd + k] = -2.0;
        hi[nd + k] = 2.0;
        step[nd + k] = 0.1;
      }
    }
    nlopt::opt opt(nlopt::LN_COBYLA, n);
    opt.set_lower_bounds(lo);
    opt.set_upper_bounds(hi);
    opt.set_min_objective(balanced_objective, &b);
    opt.set_xtol_abs(std::vector<double>(n, options.xtol_log));
    opt.set_ftol_rel(options.ftol_rel);
    opt.set_maxeval(options.max_evaluations);
    opt.set_initial_step(step);
    run_cobyla(opt, x);
    b.decode(x.data());
    for (long k = 0; k < nd; ++k) {
      e.axes[dims[k]] = b.a[k];
      e.center[dims[k]] = b.p[k];
    }
    e.evaluations = b.evaluations;
    e.energy = b.energy_of(b.a, b.p);
    return e;
  }

  Problem problem;
  problem.energy = options.energy;
  problem.positives = positives;
  problem.sq.resize(static_cast<long>(rows.size()), nd);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    for (long k = 0; k < nd; ++k) {
      const double t = descriptor(rows[r], dims[k]) - e.center[dims[k]];
      problem.sq(static_cast<long>(r), k) = t * t;
    }
  }
  problem.inv2.resize(nd);
  std::vector<double> a(dims.size(), r0);
  nlopt::opt opt(nlopt::LN_COBYLA, static_cast<unsigned>(dims.size()));
  opt.set_lower_bounds(std::vector<double>(dims.size(), options.min_axis));
  opt.set_upper_bounds(std::vector<double>(dims.size(), std::max(4.0 * r0, 10 * options.min_axis)));
  opt.set_min_objective(objective, &problem);
  opt.set_xtol_rel(options.xtol_rel);
  opt.set_maxeval(options.max_evaluations);
  opt.set_initial_step(std::vector<double>(dims.size(), 0.25 * r0));
  run_cobyla(opt, a);
  for (std::size_t k = 0; k < dims.size(); ++k) e.axes[dims[k]] = a[k];
  e.evaluations = problem.evaluations;
  e.energy = problem(a.data());
  return e;
}

}  // namespace graft::select
