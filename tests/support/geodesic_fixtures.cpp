#include "tests/support/geodesic_fixtures.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <queue>
#include <random>
#include <sstream>
#include <stdexcept>

#include "core/mesh/io.hpp"
#include "tests/support/test_support.hpp"

namespace graft::testing {

Surface icosphere(int levels, double jitter, unsigned seed) {
  const double p = (1.0 + std::sqrt(5.0)) / 2.0;
  Surface s;
  for (auto v : {Vec3(-1, p, 0), Vec3(1, p, 0), Vec3(-1, -p, 0), Vec3(1, -p, 0), Vec3(0, -1, p), Vec3(0, 1, p),
                 Vec3(0, -1, -p), Vec3(0, 1, -p), Vec3(p, 0, -1), Vec3(p, 0, 1), Vec3(-p, 0, -1), Vec3(-p, 0, 1)})
    s.vertices.push_back(v.normalized());
  s.faces = {{0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
             {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
             {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (int l = 0; l < levels; ++l) {
    s = midpoint_subdivide(s);
    for (auto& v : s.vertices) v.normalize();
  }
  const double edge = 1.1 / std::pow(2.0, levels);  // about the icosphere's edge length
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (auto& v : s.vertices) {
    v += jitter * edge * Vec3(u(rng), u(rng), u(rng));
    v.normalize();
  }
  return s;
}

Surface jittered_plane(int n, double jitter, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Surface s;
  const double h = 1.0 / n;
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) {
      Vec3 p(i * h, j * h, 0.0);
      if (i > 0 && i < n && j > 0 && j < n) p += Vec3(u(rng), u(rng), 0.0) * (jitter * h);
      s.vertices.push_back(p);
    }
  auto id = [n](int i, int j) { return j * (n + 1) + i; };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      const int a = id(i, j), b = id(i + 1, j), c = id(i + 1, j + 1), d = id(i, j + 1);
      if (rng() % 2) {
        s.faces.push_back({a, b, c});
        s.faces.push_back({a, c, d});
      } else {
        s.faces.push_back({a, b, d});
        s.faces.push_back({b, c, d});
      }
    }
  return s;
}

std::vector<double> edge_dijkstra(const Surface& s, const std::vector<int>& sources) {
  std::vector<std::vector<std::pair<int, double>>> adj(s.vertices.size());
  for (const Tri& t : s.faces)
    for (int k = 0; k < 3; ++k) {
      const int a = t[k], b = t[(k + 1) % 3];
      const double w = (s.vertices[a] - s.vertices[b]).norm();
      adj[a].push_back({b, w});
      adj[b].push_back({a, w});
    }
  std::vector<double> d(s.vertices.size(), std::numeric_limits<double>::infinity());
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> q;
  for (int v : sources) {
    d[v] = 0.0;
    q.push({0.0, v});
  }
  while (!q.empty()) {
    const auto [dv, v] = q.top();
    q.pop();
    if (dv > d[v]) continue;
    for (const auto& [w, l] : adj[v])
      if (dv + l < d[w]) {
        d[w] = dv + l;
        q.push({d[w], w});
      }
  }
  return d;
}

LabeledSurface read_psb(const std::string& off_path, const std::string& labels_path) {
  LoadOptions options;
  options.labels = labels_path;
  const Mesh mesh = load_mesh(off_path, options);
  LabeledSurface out;
  out.surface = mesh.to_surface();
  out.names = mesh.label_names();
  out.face_label = mesh.labels().face;
  return out;
}

std::vector<int> label_vertices(const Surface& s, const std::vector<int>& face_label, int label) {
  std::vector<int> vs;
  for (int f = 0; f < s.num_faces(); ++f)
    if (face_label[f] == label) vs.insert(vs.end(), s.faces[f].begin(), s.faces[f].end());
  std::sort(vs.begin(), vs.end());
  vs.erase(std::unique(vs.begin(), vs.end()), vs.end());
  return vs;
}

std::string psb_dir() { return graft::test::psb_dir().string(); }

ErrorStats compare(const std::vector<double>& a, const std::vector<double>& reference) {
  ErrorStats e;
  double sum = 0.0;
  int count = 0;
  for (std::size_t i = 0; i < a.size() && i < reference.size(); ++i) {
    if (!std::isfinite(a[i]) || !std::isfinite(reference[i])) continue;
    const double d = std::abs(a[i] - reference[i]);
    sum += d;
    e.max = std::max(e.max, d);
    e.largest = std::max(e.largest, reference[i]);
    ++count;
  }
  e.mean = count ? sum / count : 0.0;
  return e;
}

}  // namespace graft::testing
