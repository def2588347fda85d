#include "core/structure/match.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <numeric>
#include <queue>
#include <set>
#include <tuple>

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>

#include "core/util/timing.hpp"

namespace graft::structure {
namespace {

struct MatchCandidate {
  int tier;  // 0: from an expansion when expand_first, else 1
  double cost;
  int a, b;
  bool operator>(const MatchCandidate& o) const {
    return std::tie(tier, cost, a, b) > std::tie(o.tier, o.cost, o.a, o.b);
  }
};

// d of Sec. 3.2 for a pair of nodes, with the per-node structure computed once. With placements
// (the source's already carried by the fitted rotation), the placement term too.
class PairCost {
 public:
  PairCost(const ReebGraph& a, const ReebGraph& b, const MatchOptions& o)
      : ga_(a), gb_(b), o_(o), sa_(node_structure(a)), sb_(node_structure(b)) {}
  void place(std::vector<Vec3> carried_a, const std::vector<Vec3>* pb) {
    carried_a_ = std::move(carried_a);
    pb_ = pb;
  }
  NodePair operator()(int a, int b) const {
    NodePair p{a, b, 0, 0, 0, 0, 0, 0, 0};
    p.geometric = descriptor_distance(ga_.nodes[a].descriptor, gb_.nodes[b].descriptor);
    p.function = std::abs(ga_.nodes[a].f_mean - gb_.nodes[b].f_mean);
    p.structural = structural_term(sa_[a], sb_[b]);
    p.size = size_term(sa_[a], sb_[b]);
    p.area = relative_difference(ga_.nodes[a].area, gb_.nodes[b].area);
    p.cost = o_.geometry_weight * p.geometric + o_.function_weight * p.function + o_.area_weight * p.area;
    if (o_.structure) p.cost += o_.structure_weight * p.structural + o_.size_weight * p.size;
    if (pb_ != nullptr) {
      p.placement = (carried_a_[a] - (*pb_)[b]).norm();
      p.cost += o_.placement_weight * p.placement;
    }
    return p;
  }
  const std::vector<NodeStructure>& source_structure() const { return sa_; }
  const std::vector<NodeStructure>& target_structure() const { return sb_; }

 private:
  const ReebGraph& ga_;
  const ReebGraph& gb_;
  const MatchOptions& o_;
  std::vector<NodeStructure> sa_, sb_;
  std::vector<Vec3> carried_a_;
  const std::vector<Vec3>* pb_ = nullptr;
};

// Matching::reach: breadth-first from every matched node at once (in cost order, so that of two
// equally near matched nodes the cheaper pair leads), each step taken in the source graph is
// taken in the target graph from the image of where it started: to a child for a child, a parent
// for a parent, the cheapest by d among those no node holds yet, else the cheapest of all; where
// the target node has no neighbour that way, the step stays on it.
std::vector<int> extend_reach(const ReebGraph& ga, const ReebGraph& gb, const Matching& m, const PairCost& cost,
                              std::vector<double>& reach_cost) {
  std::vector<int> reach = m.source_to_target;
  reach_cost.assign(reach.size(), 0.0);
  for (const NodePair& p : m.pairs) reach_cost[p.source] = p.cost;
  std::vector<char> held(gb.nodes.size(), 0);
  for (int t : reach)
    if (t >= 0) held[t] = 1;
  const auto ca = ga.children(), pa = ga.parents(), cb = gb.children(), pb = gb.parents();
  std::vector<NodePair> by_cost = m.pairs;
  std::stable_sort(by_cost.begin(), by_cost.end(),
                   [](const NodePair& x, const NodePair& y) { return x.cost < y.cost; });
  std::deque<int> queue;
  for (const NodePair& p : by_cost) queue.push_back(p.source);
  auto step = [&](int w, const std::vector<int>& options_in_target, int from) {
    int best = -1, best_free = -1;
    double c_best = 0, c_free = 0;
    for (int y : options_in_target) {
      const double c = cost(w, y).cost;
      if (best < 0 || c < c_best) best = y, c_best = c;
      if (!held[y] && (best_free < 0 || c < c_free)) best_free = y, c_free = c;
    }
    return best_free >= 0 ? best_free : best >= 0 ? best : from;
  };
  while (!queue.empty()) {
    const int v = queue.front();
    queue.pop_front();
    for (int w : ca[v])
      if (reach[w] < 0) reach[w] = step(w, cb[reach[v]], reach[v]), held[reach[w]] = 1, queue.push_back(w);
    for (int w : pa[v])
      if (reach[w] < 0) reach[w] = step(w, pb[reach[v]], reach[v]), held[reach[w]] = 1, queue.push_back(w);
  }
  for (std::size_t w = 0; w < reach.size(); ++w)
    if (reach[w] >= 0 && m.source_to_target[w] < 0) reach_cost[w] = cost(static_cast<int>(w), reach[w]).cost;
  return reach;
}

std::set<std::pair<int, int>> match_arc_set(const ReebGraph& g) {
  std::set<std::pair<int, int>> s;
  for (const auto& arc : g.arcs) s.insert({arc.from, arc.to});
  return s;
}

// The rotation or reflection R minimizing sum w |R x - y|^2 (orthogonal Procrustes by an SVD; the
// placements are centred on their meshes already, and scaled by them). det +1 or -1: only that
// kind; 0: whichever fits better (a mirror is allowed: a left hand against a right one).
Eigen::Matrix3d match_procrustes(const std::vector<Vec3>& x, const std::vector<Vec3>& y, const std::vector<double>& w,
                                 int det) {
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (std::size_t k = 0; k < x.size(); ++k) cov += w[k] * x[k] * y[k].transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  if (det != 0 && (svd.matrixV() * svd.matrixU().transpose()).determinant() * det < 0) d(2, 2) = -1.0;
  return svd.matrixV() * d * svd.matrixU().transpose();
}

// R from the matched pairs, w the smaller patch area of a pair (the body and the palm weigh more
// than a fingertip), refitted once without the pairs farther than twice the weighted median
// residual (a swapped finger must not turn the fit).
Eigen::Matrix3d match_fit_orientation(const ReebGraph& ga, const ReebGraph& gb, const std::vector<NodePair>& pairs,
                                      const std::vector<Vec3>& pa, const std::vector<Vec3>& pb) {
  if (pairs.empty()) return Eigen::Matrix3d::Identity();
  std::vector<Vec3> x(pairs.size()), y(pairs.size());
  std::vector<double> w(pairs.size());
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    x[k] = pa[pairs[k].source], y[k] = pb[pairs[k].target];
    w[k] = std::min(ga.nodes[pairs[k].source].area, gb.nodes[pairs[k].target].area);
  }
  const Eigen::Matrix3d r = match_procrustes(x, y, w, 0);
  std::vector<std::pair<double, double>> sorted(pairs.size());  // (residual, weight)
  double total = 0;
  for (std::size_t k = 0; k < pairs.size(); ++k) sorted[k] = {(r * x[k] - y[k]).norm(), w[k]}, total += w[k];
  std::sort(sorted.begin(), sorted.end());
  double acc = 0, median = sorted.back().first;
  for (const auto& [res, wt] : sorted)
    if ((acc += wt) >= 0.5 * total) {
      median = res;
      break;
    }
  for (std::size_t k = 0; k < pairs.size(); ++k)
    if ((r * x[k] - y[k]).norm() > 2.0 * median) w[k] = 0;
  return match_procrustes(x, y, w, 0);
}

// Rigid ICP of the two node clouds (each node weighted by its patch's area; every node of either
// side paired with its nearest on the other), keeping r's kind (rotation or reflection). Returns
// the final mean distance of those pairs, which ranks the starts.
double match_cloud_icp(const ReebGraph& ga, const ReebGraph& gb, const std::vector<Vec3>& pa,
                       const std::vector<Vec3>& pb, Eigen::Matrix3d& r) {
  const int det = r.determinant() < 0 ? -1 : 1;
  std::vector<Vec3> x, y;
  std::vector<double> w;
  double score = 0;
  for (int it = 0; it < 12; ++it) {
    x.clear(), y.clear(), w.clear();
    double sum = 0, total = 0;
    // The source cloud carried once a round, not once a comparison.
    std::vector<Vec3> carried(pa.size());
    for (std::size_t a = 0; a < pa.size(); ++a) carried[a] = r * pa[a];
    auto nearest = [](const Vec3& p, const std::vector<Vec3>& cloud) {
      std::size_t best = 0;
      double bd = 1e300;
      for (std::size_t k = 0; k < cloud.size(); ++k)
        if (const double d = (cloud[k] - p).squaredNorm(); d < bd) bd = d, best = k;
      return std::pair<std::size_t, double>{best, std::sqrt(bd)};
    };
    for (std::size_t a = 0; a < pa.size(); ++a) {
      const auto [b, d] = nearest(carried[a], pb);
      x.push_back(pa[a]), y.push_back(pb[b]), w.push_back(ga.nodes[a].area);
      sum += ga.nodes[a].area * d, total += ga.nodes[a].area;
    }
    for (std::size_t b = 0; b < pb.size(); ++b) {
      const auto [a, d] = nearest(pb[b], carried);
      x.push_back(pa[a]), y.push_back(pb[b]), w.push_back(gb.nodes[b].area);
      sum += gb.nodes[b].area * d, total += gb.nodes[b].area;
    }
    score = total > 0 ? sum / total : 0;
    r = match_procrustes(x, y, w, det);
  }
  return score;
}

// The matching of Sec. 3.2 under a given d.
Matching match_with(const ReebGraph& ga, const ReebGraph& gb, const MatchOptions& o, const PairCost& pair_of) {
  const int na = static_cast<int>(ga.nodes.size()), nb = static_cast<int>(gb.nodes.size());
  const auto ra = relevant_nodes(pair_of.source_structure()), rb = relevant_nodes(pair_of.target_structure());
  const auto ca = ga.children(), cb = gb.children();
  const auto arcs_a = match_arc_set(ga), arcs_b = match_arc_set(gb);
  std::priority_queue<MatchCandidate, std::vector<MatchCandidate>, std::greater<>> candidates;
  for (int a = 0; a < na; ++a)
    for (int b = 0; b < nb; ++b)
      if (ra[a] && rb[b]) candidates.push({1, pair_of(a, b).cost, a, b});

  Matching m;
  m.source_to_target.assign(na, -1);
  std::vector<int> target_to_source(nb, -1);
  while (!candidates.empty()) {
    const MatchCandidate c = candidates.top();
    candidates.pop();
    if (m.source_to_target[c.a] >= 0 || target_to_source[c.b] >= 0 || c.cost > o.max_cost) continue;
    if (o.induced) {
      bool consistent = true;
      for (const NodePair& p : m.pairs) {
        if (arcs_a.count({p.source, c.a}) != arcs_b.count({p.target, c.b}) ||
            arcs_a.count({c.a, p.source}) != arcs_b.count({c.b, p.target})) {
          consistent = false;
          break;
        }
      }
      if (!consistent) continue;
    }
    m.pairs.push_back(pair_of(c.a, c.b));
    m.source_to_target[c.a] = c.b;
    target_to_source[c.b] = c.a;
    for (int x : ca[c.a])
      for (int y : cb[c.b])
        if (m.source_to_target[x] < 0 && target_to_source[y] < 0)
          candidates.push({o.expand_first ? 0 : 1, pair_of(x, y).cost, x, y});
  }
  if (o.extend) {
    m.reach = extend_reach(ga, gb, m, pair_of, m.reach_cost);
  } else {
    m.reach.assign(na, -1);
    m.reach_cost.assign(na, 0.0);
    for (const NodePair& p : m.pairs) m.reach_cost[p.source] = p.cost;
  }
  return m;
}

}  // namespace

double relative_difference(double x1, double x2) {
  const double m = std::max(x1, x2);
  return m == 0 ? 0.0 : std::abs(x1 - x2) / m;
}

std::vector<NodeStructure> node_structure(const ReebGraph& g) {
  const int n = static_cast<int>(g.nodes.size());
  std::vector<NodeStructure> s(n);
  for (const auto& arc : g.arcs) ++s[arc.from].out, ++s[arc.to].in;
  const auto below = descendants(g);
  std::vector<int> in_sub(n, -1);
  for (int v = 0; v < n; ++v) {
    s[v].sub_n = static_cast<int>(below[v].size());
    for (int d : below[v]) {
      s[v].sub_in += s[d].in;
      s[v].sub_out += s[d].out;
      in_sub[d] = v;
    }
    for (const auto& arc : g.arcs)
      if (in_sub[arc.from] == v && in_sub[arc.to] == v) s[v].sub_s += g.nodes[arc.to].area;
  }
  return s;
}

double structural_term(const NodeStructure& a, const NodeStructure& b) {
  return (relative_difference(a.in, b.in) + relative_difference(a.out, b.out) + relative_difference(a.sub_n, b.sub_n) +
          relative_difference(a.sub_in, b.sub_in) + relative_difference(a.sub_out, b.sub_out)) /
         5.0;
}

double size_term(const NodeStructure& a, const NodeStructure& b) { return relative_difference(a.sub_s, b.sub_s); }

double descriptor_distance(const std::vector<double>& d1, const std::vector<double>& d2) {
  double diff = 0, n1 = 0, n2 = 0;
  const std::size_t n = std::min(d1.size(), d2.size());
  for (std::size_t k = 0; k < n; ++k) diff += (d1[k] - d2[k]) * (d1[k] - d2[k]);
  for (double x : d1) n1 += x * x;
  for (double x : d2) n2 += x * x;
  const double den = std::sqrt(n1) + std::sqrt(n2);
  return den > 0 ? std::sqrt(diff) / den : 0.0;
}

std::vector<char> relevant_nodes(const std::vector<NodeStructure>& s) {
  double mean = 0;
  for (const auto& x : s) mean += x.sub_n;
  if (!s.empty()) mean /= static_cast<double>(s.size());
  std::vector<char> r(s.size());
  for (std::size_t v = 0; v < s.size(); ++v) r[v] = s[v].sub_n >= mean;
  return r;
}

Matching match_graphs(const ReebGraph& ga, const ReebGraph& gb, const MatchOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  const PairCost pair_of(ga, gb, o);
  Matching m = match_with(ga, gb, o, pair_of);
  m.ms = ms_since(t0);
  return m;
}

namespace {

// The matching's own mean d, each source node weighted by its patch's area, a node left out
// counting 1: it ranks the orientations tried.
double match_mean_cost(const ReebGraph& ga, const Matching& m) {
  std::vector<double> cost(ga.nodes.size(), 1.0);
  for (const NodePair& p : m.pairs) cost[p.source] = p.cost;
  double sum = 0, total = 0;
  for (std::size_t k = 0; k < ga.nodes.size(); ++k) sum += ga.nodes[k].area * cost[k], total += ga.nodes[k].area;
  return total > 0 ? sum / total : 0.0;
}

// The orientations tried: the fit to the first matching's pairs, and the eight ways to lay one
// mesh's principal axes (of its node placements, area-weighted) on the other's, each axis either
// way (rotations and reflections), each refined by ICP of the node clouds.
std::vector<Eigen::Matrix3d> match_orientation_starts(const ReebGraph& ga, const ReebGraph& gb,
                                                      const std::vector<NodePair>& pairs, const std::vector<Vec3>& pa,
                                                      const std::vector<Vec3>& pb, bool principal) {
  std::vector<Eigen::Matrix3d> starts{match_fit_orientation(ga, gb, pairs, pa, pb)};
  if (!principal) return starts;
  auto axes = [](const ReebGraph& g, const std::vector<Vec3>& p) {
    Eigen::Matrix3d c = Eigen::Matrix3d::Zero();
    for (std::size_t k = 0; k < p.size(); ++k) c += g.nodes[k].area * p[k] * p[k].transpose();
    return Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(c).eigenvectors();
  };
  const Eigen::Matrix3d ea = axes(ga, pa), eb = axes(gb, pb);
  for (int signs = 0; signs < 8; ++signs) {
    const Eigen::Vector3d s((signs & 1) ? -1.0 : 1.0, (signs & 2) ? -1.0 : 1.0, (signs & 4) ? -1.0 : 1.0);
    Eigen::Matrix3d r = eb * s.asDiagonal() * ea.transpose();
    match_cloud_icp(ga, gb, pa, pb, r);
    starts.push_back(r);
  }
  return starts;
}

// Matching::cheapest: each source node's target of least d under orientation r, and those d's
// mean, each source node weighted by its patch's area.
std::vector<int> match_cheapest(const ReebGraph& ga, const ReebGraph& gb, const Eigen::Matrix3d& r,
                                const std::vector<Vec3>& pa, const std::vector<Vec3>& pb, PairCost& pair_of,
                                double& mean_cost) {
  std::vector<Vec3> carried(pa.size());
  for (std::size_t k = 0; k < pa.size(); ++k) carried[k] = r * pa[k];
  pair_of.place(std::move(carried), &pb);
  std::vector<int> out(ga.nodes.size(), -1);
  double sum = 0, total = 0;
  for (std::size_t v = 0; v < ga.nodes.size(); ++v) {
    double best = 1e300;
    for (std::size_t t = 0; t < gb.nodes.size(); ++t)
      if (const double c = pair_of(static_cast<int>(v), static_cast<int>(t)).cost; c < best)
        best = c, out[v] = static_cast<int>(t);
    if (out[v] >= 0) sum += ga.nodes[v].area * best, total += ga.nodes[v].area;
  }
  mean_cost = total > 0 ? sum / total : 0.0;
  return out;
}

}  // namespace

Matching match_graphs(const ReebGraph& ga, const ReebGraph& gb, const MatchOptions& o, const std::vector<Vec3>& pa,
                      const std::vector<Vec3>& pb) {
  const auto t0 = std::chrono::steady_clock::now();
  PairCost pair_of(ga, gb, o);
  Matching m = match_with(ga, gb, o, pair_of);
  if (o.placement_weight > 0 && pa.size() == ga.nodes.size() && pb.size() == gb.nodes.size()) {
    double best_score = 1e300;
    Matching best;
    for (const Eigen::Matrix3d& start : match_orientation_starts(ga, gb, m.pairs, pa, pb, o.placement_starts)) {
      Eigen::Matrix3d r = start;
      Matching mr;
      for (int round = 0; round <= o.placement_rounds; ++round) {
        if (round > 0) r = match_fit_orientation(ga, gb, mr.pairs, pa, pb);
        std::vector<Vec3> carried(pa.size());
        for (std::size_t k = 0; k < pa.size(); ++k) carried[k] = r * pa[k];
        pair_of.place(std::move(carried), &pb);
        mr = match_with(ga, gb, o, pair_of);
      }
      mr.orientation = r;
      mr.oriented = true;
      double cheapest_cost = 0;
      mr.cheapest = match_cheapest(ga, gb, r, pa, pb, pair_of, cheapest_cost);
      double score = match_mean_cost(ga, mr);
      if (o.rank_cheapest) score = 0.5 * (score + cheapest_cost);
      if (score < best_score) best_score = score, best = std::move(mr);
    }
    m = std::move(best);
  }
  m.ms = ms_since(t0);
  return m;
}

std::vector<Vec3> node_placement(const Mesh& mesh, const ReebGraph& graph) {
  std::vector<Vec3> c = node_centroids(mesh, graph);
  double area = 0;
  for (auto fh : mesh.tri().faces()) area += mesh.tri().calc_face_area(fh);
  Vec3 centre = Vec3::Zero();
  double total = 0;
  for (std::size_t k = 0; k < c.size(); ++k) centre += graph.nodes[k].area * c[k], total += graph.nodes[k].area;
  if (total > 0) centre /= total;
  const double scale = area > 0 ? 1.0 / std::sqrt(area) : 1.0;
  for (Vec3& p : c) p = (p - centre) * scale;
  return c;
}

bool is_common_subgraph(const ReebGraph& a, const ReebGraph& b, const std::vector<NodePair>& pairs) {
  std::set<int> sa, sb;
  for (const auto& p : pairs) {
    if (p.source < 0 || p.source >= static_cast<int>(a.nodes.size()) || p.target < 0 ||
        p.target >= static_cast<int>(b.nodes.size()))
      return false;
    if (!sa.insert(p.source).second || !sb.insert(p.target).second) return false;
  }
  const auto arcs_a = match_arc_set(a), arcs_b = match_arc_set(b);
  for (const auto& p : pairs)
    for (const auto& q : pairs)
      if (arcs_a.count({p.source, q.source}) != arcs_b.count({p.target, q.target})) return false;
  return true;
}

Labels transfer_labels(const ReebGraph& source, const ReebGraph& target, const Mesh& target_mesh,
                       const Matching& matching) {
  const Labels tl = target_mesh.labels();
  const int nl = static_cast<int>(tl.names.size());
  const TriMesh& tri = target_mesh.tri();
  auto area_of = [&](int f) { return tri.calc_face_area(TriMesh::FaceHandle(f)); };
  // The label carrying most of each target node's patch, and of the whole target.
  std::vector<int> node_label(target.nodes.size(), Labels::kNone);
  std::vector<double> whole(std::max(nl, 1), 0.0);
  for (std::size_t t = 0; t < target.nodes.size(); ++t) {
    std::vector<double> share(std::max(nl, 1), 0.0);
    for (int f : target.nodes[t].faces) {
      const int l = tl.face.empty() ? Labels::kNone : tl.face[f];
      if (l == Labels::kNone) continue;
      share[l] += area_of(f);
      whole[l] += area_of(f);
    }
    const auto best = std::max_element(share.begin(), share.end());
    if (*best > 0) node_label[t] = static_cast<int>(best - share.begin());
  }
  const int fallback = static_cast<int>(std::max_element(whole.begin(), whole.end()) - whole.begin());

  // Unmatched source nodes: breadth-first from all matched nodes at once over the undirected
  // graph, so each inherits from its nearest matched node; among equally near ones the cheaper
  // pair wins because matched nodes enter the queue in cost order.
  const int ns = static_cast<int>(source.nodes.size());
  std::vector<int> label(ns, Labels::kNone);
  std::vector<std::vector<int>> nbr(ns);
  for (const auto& arc : source.arcs) nbr[arc.from].push_back(arc.to), nbr[arc.to].push_back(arc.from);
  std::vector<NodePair> by_cost = matching.pairs;
  std::stable_sort(by_cost.begin(), by_cost.end(),
                   [](const NodePair& x, const NodePair& y) { return x.cost < y.cost; });
  std::deque<int> queue;
  std::vector<char> seen(ns, 0);
  auto label_of = [&](int t) { return node_label[t] == Labels::kNone ? fallback : node_label[t]; };
  for (const auto& p : by_cost) {
    label[p.source] = label_of(p.target);
    seen[p.source] = 1;
    queue.push_back(p.source);
  }
  for (int v = 0; v < ns && v < static_cast<int>(matching.reach.size()); ++v)
    if (!seen[v] && matching.reach[v] >= 0) label[v] = label_of(matching.reach[v]), seen[v] = 1;
  while (!queue.empty()) {
    const int v = queue.front();
    queue.pop_front();
    for (int w : nbr[v])
      if (!seen[w]) seen[w] = 1, label[w] = label[v], queue.push_back(w);
  }
  Labels out;
  out.names = tl.names;
  out.face.assign(source.face_node.size(), Labels::kNone);
  if (nl == 0) return out;
  for (std::size_t f = 0; f < source.face_node.size(); ++f) {
    const int l = label[source.face_node[f]];
    out.face[f] = l == Labels::kNone ? fallback : l;
  }
  return out;
}

namespace {

// Face centroids, minus the mesh's area centroid, over sqrt(area): node_placement's frame.
std::vector<Vec3> match_face_places(const Mesh& mesh) {
  const TriMesh& tri = mesh.tri();
  std::vector<Vec3> c(tri.n_faces());
  std::vector<double> a(tri.n_faces());
  Vec3 centre = Vec3::Zero();
  double total = 0;
  for (auto fh : tri.faces()) {
    Vec3 p = Vec3::Zero();
    for (auto vh : tri.fv_range(fh)) p += Vec3(tri.point(vh)[0], tri.point(vh)[1], tri.point(vh)[2]) / 3.0;
    c[fh.idx()] = p, a[fh.idx()] = tri.calc_face_area(fh);
    centre += a[fh.idx()] * p, total += a[fh.idx()];
  }
  if (total > 0) centre /= total;
  const double scale = total > 0 ? 1.0 / std::sqrt(total) : 1.0;
  for (Vec3& p : c) p = (p - centre) * scale;
  return c;
}

}  // namespace

std::vector<int> nearest_target_faces(const ReebGraph& source, const Mesh& source_mesh, const ReebGraph& target,
                                      const Mesh& target_mesh, const Matching& m, const std::vector<int>& faces,
                                      bool cheapest) {
  std::vector<int> out(faces.size(), -1);
  if (!m.oriented || source.face_node.size() != static_cast<std::size_t>(source_mesh.num_faces()) ||
      target.face_node.size() != static_cast<std::size_t>(target_mesh.num_faces()))
    return out;
  const auto fa = match_face_places(source_mesh), fb = match_face_places(target_mesh);
  const auto pa = node_placement(source_mesh, source), pb = node_placement(target_mesh, target);
  // The asked faces by node, so that each target patch is sorted once.
  std::vector<std::vector<std::size_t>> by_node(source.nodes.size());
  for (std::size_t k = 0; k < faces.size(); ++k)
    if (faces[k] >= 0 && faces[k] < static_cast<int>(source.face_node.size()))
      by_node[static_cast<std::size_t>(source.face_node[faces[k]])].push_back(k);
  for (std::size_t v = 0; v < source.nodes.size(); ++v) {
    if (by_node[v].empty()) continue;
    const int t = cheapest && v < m.cheapest.size() && m.cheapest[v] >= 0 ? m.cheapest[v]
                  : v < m.reach.size() && m.reach[v] >= 0                 ? m.reach[v]
                                                                          : m.source_to_target[v];
    if (t < 0) continue;
    // The target patch's faces sorted by x: a query scans outwards from its own x and stops
    // where x alone is farther than the nearest found (exact; a patch has up to a few thousand
    // faces, too few to be worth a tree).
    std::vector<std::pair<double, int>> by_x;
    for (int g : target.nodes[static_cast<std::size_t>(t)].faces) by_x.emplace_back(fb[g].x(), g);
    std::sort(by_x.begin(), by_x.end());
    for (std::size_t k : by_node[v]) {
      const Vec3 q = m.orientation * (fa[faces[k]] - pa[v]) + pb[t];
      int best = -1;
      double bd = 1e300;
      const auto start = std::lower_bound(by_x.begin(), by_x.end(), std::pair<double, int>{q.x(), -1});
      auto consider = [&](const std::pair<double, int>& e) {
        const double dx = e.first - q.x();
        if (dx * dx >= bd) return false;
        if (const double d = (fb[e.second] - q).squaredNorm(); d < bd) bd = d, best = e.second;
        return true;
      };
      for (auto it = start; it != by_x.end() && consider(*it); ++it) {
      }
      for (auto it = start; it != by_x.begin() && consider(*(it - 1)); --it) {
      }
      out[k] = best;
    }
  }
  return out;
}

namespace {

// Each face of a matched (or reached) source node takes the label of the nearest face of its
// target node, or of its cheapest one (nearest_target_faces).
Labels match_nearest_transfer(const ReebGraph& source, const Mesh& source_mesh, const ReebGraph& target,
                              const Mesh& target_mesh, const Matching& m, const Labels& carried, bool cheapest) {
  Labels out = carried;
  const Labels tl = target_mesh.labels();
  if (tl.face.empty()) return out;
  std::vector<int> faces(static_cast<std::size_t>(source_mesh.num_faces()));
  std::iota(faces.begin(), faces.end(), 0);
  const std::vector<int> near = nearest_target_faces(source, source_mesh, target, target_mesh, m, faces, cheapest);
  for (std::size_t f = 0; f < faces.size(); ++f)
    if (near[f] >= 0 && tl.face[near[f]] != Labels::kNone) out.face[f] = tl.face[near[f]];
  return out;
}

}  // namespace

Labels transfer_labels(const ReebGraph& source, const Mesh& source_mesh, const ReebGraph& target,
                       const Mesh& target_mesh, const Matching& matching, const RefineOptions& refine) {
  Labels carried = transfer_labels(source, target, target_mesh, matching);
  if (refine.nearest && matching.oriented && source_mesh.num_faces() == static_cast<int>(carried.face.size()))
    carried = match_nearest_transfer(source, source_mesh, target, target_mesh, matching, carried, refine.cheapest);
  if (!(refine.reach > 0) || source_mesh.num_faces() != static_cast<int>(carried.face.size())) return carried;
  return refine_borders(source_mesh, carried, refine);
}

double labeled_area_share(const Mesh& mesh, const Labels& predicted, const Labels& truth) {
  const TriMesh& tri = mesh.tri();
  double good = 0, total = 0;
  for (auto fh : tri.faces()) {
    const double a = tri.calc_face_area(fh);
    total += a;
    const std::size_t f = static_cast<std::size_t>(fh.idx());
    if (f >= predicted.face.size() || f >= truth.face.size()) continue;
    const int p = predicted.face[f], t = truth.face[f];
    if (p == Labels::kNone || t == Labels::kNone) continue;
    if (label_key(predicted.names[p]) == label_key(truth.names[t])) good += a;
  }
  return total > 0 ? good / total : 0.0;
}

std::vector<int> painted_nodes(const Mesh& mesh, const ReebGraph& graph, const std::vector<int>& vertices) {
  const TriMesh& tri = mesh.tri();
  std::vector<char> on(tri.n_vertices(), 0);
  for (int v : vertices)
    if (v >= 0 && v < static_cast<int>(on.size())) on[v] = 1;
  std::vector<double> painted(graph.nodes.size(), 0.0), total(graph.nodes.size(), 0.0);
  for (auto fh : tri.faces()) {
    int count = 0;
    for (auto vh : tri.fv_range(fh)) count += on[vh.idx()];
    const double a = tri.calc_face_area(fh);
    const int n = graph.face_node[fh.idx()];
    total[n] += a;
    if (count >= 2) painted[n] += a;
  }
  std::vector<int> out;
  int best = -1;
  double best_share = 0;
  for (std::size_t n = 0; n < graph.nodes.size(); ++n) {
    const double share = total[n] > 0 ? painted[n] / total[n] : 0.0;
    if (share >= 0.5) out.push_back(static_cast<int>(n));
    if (share > best_share) best_share = share, best = static_cast<int>(n);
  }
  if (out.empty() && best >= 0) out.push_back(best);
  if (out.empty() && !vertices.empty() && !graph.nodes.empty()) {
    // A selection of lone vertices paints no face: take the node of a face around the first one.
    for (auto fh : tri.vf_range(TriMesh::VertexHandle(vertices.front()))) {
      out.push_back(graph.face_node[fh.idx()]);
      break;
    }
  }
  return out;
}

nlohmann::json to_json(const Matching& m, const ReebGraph& source, const ReebGraph& target) {
  nlohmann::json j;
  j["pairs"] = nlohmann::json::array();
  for (const NodePair& p : m.pairs) {
    j["pairs"].push_back({{"source_node", p.source},
                          {"target_node", p.target},
                          {"cost", p.cost},
                          {"geometric", p.geometric},
                          {"function", p.function},
                          {"structural", p.structural},
                          {"size", p.size},
                          {"placement", p.placement},
                          {"area", p.area},
                          {"source_faces", source.nodes[p.source].faces},
                          {"target_faces", target.nodes[p.target].faces}});
  }
  std::vector<int> unmatched;
  for (std::size_t v = 0; v < m.source_to_target.size(); ++v)
    if (m.source_to_target[v] < 0) unmatched.push_back(static_cast<int>(v));
  j["unmatched_source_nodes"] = unmatched;
  if (!m.cheapest.empty()) j["cheapest_target_nodes"] = m.cheapest;  // per source node
  j["source_nodes"] = source.nodes.size();
  j["target_nodes"] = target.nodes.size();
  return j;
}

}  // namespace graft::structure
