#include "core/correspond/graph.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <utility>

#include "core/mesh/adjacency.hpp"

namespace graft::correspond {

Neighbourhoods nearest_along_surface(const Surface& surface, int k) {
  return nearest_along_graph(vertex_neighbours(surface.faces, surface.num_vertices()), surface.vertices, k);
}

Neighbourhoods nearest_along_graph(const Csr& nbr, const std::vector<Vec3>& points, int k) {
  const int n = static_cast<int>(points.size());
  Neighbourhoods out;
  out.rows = n;
  out.k = k;
  out.index.assign(static_cast<std::size_t>(n) * k, 0);
  // A local Dijkstra per vertex that stops after k settled vertices: a few dozen heap operations,
  // with the distances kept in a small list instead of an n-sized array.
  using Item = std::pair<double, int>;
  std::vector<std::pair<int, double>> seen;
  for (int v = 0; v < n; ++v) {
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
    seen.clear();
    std::vector<int> settled;
    heap.push({0.0, v});
    auto best = [&](int u) -> double* {
      for (auto& s : seen)
        if (s.first == u) return &s.second;
      return nullptr;
    };
    seen.push_back({v, 0.0});
    std::vector<int> done;
    while (!heap.empty() && static_cast<int>(settled.size()) < k) {
      const auto [d, u] = heap.top();
      heap.pop();
      if (std::find(done.begin(), done.end(), u) != done.end()) continue;
      done.push_back(u);
      if (u != v) settled.push_back(u);
      for (int w : nbr[u]) {
        const double nd = d + (points[u] - points[w]).norm();
        double* b = best(w);
        if (!b) {
          seen.push_back({w, nd});
          heap.push({nd, w});
        } else if (nd < *b) {
          *b = nd;
          heap.push({nd, w});
        }
      }
    }
    for (int j = 0; j < k; ++j) {
      const int fill = settled.empty() ? v : settled.back();
      out.index[static_cast<std::size_t>(v) * k + j] = j < static_cast<int>(settled.size()) ? settled[j] : fill;
    }
  }
  return out;
}

CoarseLevel graclus_coarsen(const Csr& adj, const std::vector<Vec3>& points) {
  const int n = static_cast<int>(points.size());
  double total = 0;
  long edges = 0;
  for (int i = 0; i < n; ++i)
    for (int j : adj[i]) total += (points[i] - points[j]).norm(), ++edges;
  const double mean = edges > 0 && total > 0 ? total / static_cast<double>(edges) : 1.0;
  auto weight = [&](int i, int j) {
    const double r = (points[i] - points[j]).norm() / mean;
    return std::exp(-r * r);
  };
  std::vector<double> degree(n, 0.0);
  for (int i = 0; i < n; ++i)
    for (int j : adj[i]) degree[i] += weight(i, j);
  CoarseLevel out;
  out.parent.assign(n, -1);
  for (int i = 0; i < n; ++i) {
    if (out.parent[i] >= 0) continue;
    int best = -1;
    double best_cut = -1;
    for (int j : adj[i]) {
      if (j == i || out.parent[j] >= 0) continue;
      const double cut = weight(i, j) * (1.0 / std::max(degree[i], 1e-300) + 1.0 / std::max(degree[j], 1e-300));
      if (cut > best_cut) best_cut = cut, best = j;
    }
    const int c = out.nodes++;
    out.parent[i] = c;
    if (best >= 0) out.parent[best] = c;
    out.members.push_back({i, best >= 0 ? best : i});
    out.points.push_back(best >= 0 ? Vec3(0.5 * (points[i] + points[best])) : points[i]);
  }
  // The clusters' adjacency, each neighbour once, in the order its finer edges are met.
  std::vector<int> mark(out.nodes, -1);
  out.adjacency.first.assign(1, 0);
  out.adjacency.items.clear();
  for (int c = 0; c < out.nodes; ++c) {
    for (int m : out.members[c])
      for (int j : adj[m]) {
        const int d = out.parent[j];
        if (d == c || mark[d] == c) continue;
        mark[d] = c;
        out.adjacency.items.push_back(d);
      }
    out.adjacency.first.push_back(static_cast<int>(out.adjacency.items.size()));
  }
  return out;
}

std::vector<float> lle_weights(const std::vector<Vec3>& points, const Neighbourhoods& nbrs, double regularization) {
  const int k = nbrs.k;
  std::vector<float> w(static_cast<std::size_t>(nbrs.rows) * k);
  Eigen::MatrixXd z(k, 3), gram(k, k);
  for (int i = 0; i < nbrs.rows; ++i) {
    const int* row = nbrs.row(i);
    for (int j = 0; j < k; ++j) z.row(j) = (points[row[j]] - points[i]).transpose();
    gram = z * z.transpose();
    const double trace = gram.trace();
    // A vertex whose neighbours all coincide with it has a zero Gram matrix: equal weights.
    const double reg = trace > 0 ? regularization * trace : 1.0;
    gram.diagonal().array() += reg;
    Eigen::VectorXd sol = gram.ldlt().solve(Eigen::VectorXd::Ones(k));
    const double sum = sol.sum();
    if (!std::isfinite(sum) || std::abs(sum) < 1e-300)
      sol.setConstant(1.0), sol /= k;
    else
      sol /= sum;
    for (int j = 0; j < k; ++j) w[static_cast<std::size_t>(i) * k + j] = static_cast<float>(sol[j]);
  }
  return w;
}

double surface_area(const Surface& surface) {
  double a = 0;
  for (const Tri& t : surface.faces)
    a +=
        0.5 *
        (surface.vertices[t[1]] - surface.vertices[t[0]]).cross(surface.vertices[t[2]] - surface.vertices[t[0]]).norm();
  return a;
}

void edge_dijkstra(const Surface& surface, const std::vector<int>& sources, std::vector<double>& distance,
                   std::vector<int>* nearest_source) {
  const int n = surface.num_vertices();
  const Csr nbr = vertex_neighbours(surface.faces, n);
  distance.assign(n, std::numeric_limits<double>::infinity());
  std::vector<int> from(n, -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
  for (int s : sources) {
    if (distance[s] == 0) continue;
    distance[s] = 0;
    from[s] = s;
    heap.push({0.0, s});
  }
  while (!heap.empty()) {
    const auto [d, u] = heap.top();
    heap.pop();
    if (d > distance[u]) continue;
    for (int w : nbr[u]) {
      const double nd = d + (surface.vertices[u] - surface.vertices[w]).norm();
      if (nd < distance[w]) {
        distance[w] = nd;
        from[w] = from[u];
        heap.push({nd, w});
      }
    }
  }
  if (nearest_source) *nearest_source = std::move(from);
}

}  // namespace graft::correspond
