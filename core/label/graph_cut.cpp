#include "core/label/graph_cut.hpp"

#include <boost/graph/adjacency_list.hpp>
#include <boost/graph/boykov_kolmogorov_max_flow.hpp>

#include <algorithm>
#include <cmath>

#include "core/util/error.hpp"

namespace graft::label {
namespace {

using Traits = boost::adjacency_list_traits<boost::vecS, boost::vecS, boost::directedS>;
using Graph = boost::adjacency_list<
    boost::vecS, boost::vecS, boost::directedS,
    boost::property<
        boost::vertex_index_t, long,
        boost::property<boost::vertex_color_t, boost::default_color_type,
                        boost::property<boost::vertex_distance_t, long,
                                        boost::property<boost::vertex_predecessor_t, Traits::edge_descriptor>>>>,
    boost::property<boost::edge_capacity_t, double,
                    boost::property<boost::edge_residual_capacity_t, double,
                                    boost::property<boost::edge_reverse_t, Traits::edge_descriptor>>>>;

// Adds u->v with capacity cu and v->u with capacity cv, each the other's reverse.
void add_pair(Graph& g, long u, long v, double cu, double cv) {
  auto cap = get(boost::edge_capacity, g);
  auto rev = get(boost::edge_reverse, g);
  const auto e = add_edge(u, v, g).first;
  const auto r = add_edge(v, u, g).first;
  cap[e] = cu;
  cap[r] = cv;
  rev[e] = r;
  rev[r] = e;
}

struct Incidence {
  std::vector<int> start, other;
  std::vector<double> weight;
};

Incidence incidence(const LabelingEnergy& E) {
  Incidence inc;
  const int n = E.num_nodes();
  inc.start.assign(n + 1, 0);
  for (const auto& a : E.arcs) {
    ++inc.start[a[0] + 1];
    ++inc.start[a[1] + 1];
  }
  for (int i = 0; i < n; ++i) inc.start[i + 1] += inc.start[i];
  inc.other.resize(inc.start[n]);
  inc.weight.resize(inc.start[n]);
  std::vector<int> fill(inc.start.begin(), inc.start.end() - 1);
  for (std::size_t k = 0; k < E.arcs.size(); ++k) {
    const auto& a = E.arcs[k];
    inc.other[fill[a[0]]] = a[1];
    inc.weight[fill[a[0]]++] = E.weight[k];
    inc.other[fill[a[1]]] = a[0];
    inc.weight[fill[a[1]]++] = E.weight[k];
  }
  return inc;
}

// One alpha-beta swap: the faces labeled alpha or beta choose between the two by a minimum cut
// (source side = alpha). Returns true if some label changed.
bool swap_move(const LabelingEnergy& E, const Incidence& inc, int alpha, int beta, std::vector<int>& labels) {
  std::vector<int> nodes;
  for (int i = 0; i < E.num_nodes(); ++i)
    if (labels[i] == alpha || labels[i] == beta) nodes.push_back(i);
  if (nodes.empty()) return false;
  std::vector<long> local(E.num_nodes(), -1);
  for (std::size_t k = 0; k < nodes.size(); ++k) local[nodes[k]] = static_cast<long>(k);
  const long s = static_cast<long>(nodes.size()), t = s + 1;
  Graph g(nodes.size() + 2);
  const double cab = E.compat(alpha, beta), cba = E.compat(beta, alpha);
  for (std::size_t k = 0; k < nodes.size(); ++k) {
    const int i = nodes[k];
    double da = E.unary(i, alpha), db = E.unary(i, beta);
    for (int q = inc.start[i]; q < inc.start[i + 1]; ++q) {
      const int j = inc.other[q];
      if (local[j] >= 0) {
        // Each arc once, from its smaller node. The swap only cuts alpha-beta pairs, whose cost
        // is symmetric in use (compat is symmetrized by the callers; take the mean to be safe).
        if (j > i) {
          const double c = inc.weight[q] * 0.5 * (cab + cba);
          if (c > 0) add_pair(g, static_cast<long>(k), local[j], c, c);
        }
      } else {
        da += inc.weight[q] * E.compat(alpha, labels[j]);
        db += inc.weight[q] * E.compat(beta, labels[j]);
      }
    }
    const double m = std::min(da, db);
    // Source side means alpha: the s->i arc is cut when i takes beta, the i->t arc when alpha.
    if (db - m > 0) add_pair(g, s, static_cast<long>(k), db - m, 0.0);
    if (da - m > 0) add_pair(g, static_cast<long>(k), t, da - m, 0.0);
  }
  boost::boykov_kolmogorov_max_flow(g, s, t);
  auto color = get(boost::vertex_color, g);
  bool changed = false;
  for (std::size_t k = 0; k < nodes.size(); ++k) {
    const int want = color[static_cast<long>(k)] == boost::black_color ? alpha : beta;
    if (labels[nodes[k]] != want) {
      labels[nodes[k]] = want;
      changed = true;
    }
  }
  return changed;
}

}  // namespace

double LabelingEnergy::value(const std::vector<int>& labels) const {
  double e = 0;
  for (int i = 0; i < num_nodes(); ++i) e += unary(i, labels[i]);
  for (std::size_t k = 0; k < arcs.size(); ++k) e += weight[k] * compat(labels[arcs[k][0]], labels[arcs[k][1]]);
  return e;
}

std::vector<int> unary_labels(const Eigen::MatrixXd& unary) {
  std::vector<int> out(unary.rows(), 0);
  for (int i = 0; i < unary.rows(); ++i) unary.row(i).minCoeff(&out[i]);
  return out;
}

SwapResult alpha_beta_swap(const LabelingEnergy& E, std::vector<int> initial, int max_sweeps) {
  const int n = E.num_nodes(), K = E.num_labels();
  if (E.weight.size() != E.arcs.size() || E.compat.rows() != K || E.compat.cols() != K)
    throw InputError("labeling energy: arcs, weights and compatibilities do not match");
  SwapResult r;
  r.labels = initial.empty() ? unary_labels(E.unary) : std::move(initial);
  if (static_cast<int>(r.labels.size()) != n)
    throw InputError("labeling energy: the initial labeling has the wrong size");
  const Incidence inc = incidence(E);
  double current = E.value(r.labels);
  r.energies.push_back(current);
  for (int sweep = 0; sweep < max_sweeps; ++sweep) {
    const double before = current;
    for (int a = 0; a < K; ++a) {
      for (int b = a + 1; b < K; ++b) {
        std::vector<int> trial = r.labels;
        if (!swap_move(E, inc, a, b, trial)) continue;
        const double e = E.value(trial);
        if (e <= current) {
          current = e;
          r.labels.swap(trial);
        }
      }
    }
    r.energies.push_back(current);
    ++r.sweeps;
    if (before - current <= 1e-9 * std::max(1.0, std::abs(before))) break;
  }
  return r;
}

}  // namespace graft::label
