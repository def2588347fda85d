#include "core/select/landmarks.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <queue>
#include <utility>

#include "core/mesh/topology.hpp"

namespace graft::select {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct Paths {
  std::vector<double> distance;
  std::vector<int> previous;
};

// Dijkstra over mesh edges from `sources`, through the vertices with allowed[v] (all when empty).
// Boost's dijkstra_shortest_paths would need a graph adaptor over OpenMesh for these few lines.
Paths dijkstra(const Mesh& mesh, const std::vector<int>& sources, const std::vector<char>& allowed) {
  const TriMesh& tri = mesh.tri();
  const int n = mesh.num_vertices();
  Paths p{std::vector<double>(static_cast<std::size_t>(n), kInf), std::vector<int>(static_cast<std::size_t>(n), -1)};
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  for (int s : sources) {
    p.distance[s] = 0.0;
    queue.emplace(0.0, s);
  }
  while (!queue.empty()) {
    const auto [d, v] = queue.top();
    queue.pop();
    if (d > p.distance[v]) continue;
    const auto vh = tri.vertex_handle(static_cast<unsigned>(v));
    for (auto w : tri.vv_range(vh)) {
      const int u = w.idx();
      if (!allowed.empty() && !allowed[u]) continue;
      const double nd = d + (tri.point(w) - tri.point(vh)).norm();
      if (nd < p.distance[u]) {
        p.distance[u] = nd;
        p.previous[u] = v;
        queue.emplace(nd, u);
      }
    }
  }
  return p;
}

// The vertex of `path` (from its first vertex) at `fraction` of its length.
int at_fraction(const Mesh& mesh, const std::vector<int>& path, double fraction) {
  const TriMesh& tri = mesh.tri();
  std::vector<double> along{0.0};
  for (std::size_t i = 1; i < path.size(); ++i) {
    along.push_back(along.back() +
                    (tri.point(tri.vertex_handle(path[i])) - tri.point(tri.vertex_handle(path[i - 1]))).norm());
  }
  const double goal = fraction * along.back();
  std::size_t best = 0;
  for (std::size_t i = 1; i < path.size(); ++i) {
    if (std::abs(along[i] - goal) < std::abs(along[best] - goal)) best = i;
  }
  return path[best];
}

// From `v` back along `previous` to a source: [source ... v].
std::vector<int> trace(const Paths& p, int v) {
  std::vector<int> path;
  for (; v >= 0; v = p.previous[v]) path.push_back(v);
  std::reverse(path.begin(), path.end());
  return path;
}

}  // namespace

std::vector<double> edge_distances(const Mesh& mesh, const std::vector<int>& sources) {
  return dijkstra(mesh, sources, {}).distance;
}

std::vector<int> grow_by_area(const Mesh& mesh, const std::vector<double>& vertex_area, const std::vector<int>& sources,
                              double area, bool each) {
  std::vector<int> out;
  auto grow = [&](const std::vector<int>& from) {
    const TriMesh& tri = mesh.tri();
    std::vector<double> dist(static_cast<std::size_t>(mesh.num_vertices()), kInf);
    using Item = std::pair<double, int>;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
    for (int s : from) {
      dist[s] = 0.0;
      queue.emplace(0.0, s);
    }
    double got = 0.0;
    while (!queue.empty() && got < area) {
      const auto [d, v] = queue.top();
      queue.pop();
      if (d > dist[v]) continue;
      out.push_back(v);
      got += vertex_area[v];
      const auto vh = tri.vertex_handle(static_cast<unsigned>(v));
      for (auto w : tri.vv_range(vh)) {
        const double nd = d + (tri.point(w) - tri.point(vh)).norm();
        if (nd < dist[w.idx()]) {
          dist[w.idx()] = nd;
          queue.emplace(nd, w.idx());
        }
      }
    }
  };
  if (each) {
    for (int s : sources) grow({s});
  } else {
    grow(sources);
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

std::vector<Landmark> find_landmarks(const Mesh& mesh) {
  if (!mesh.has_labels()) return {};
  const TriMesh& tri = mesh.tri();
  const int n = mesh.num_vertices();
  // Label keys of the faces around each vertex.
  std::vector<std::string> key_of_label;
  for (const auto& name : mesh.label_names()) key_of_label.push_back(label_key(name));
  auto face_key = [&](int f) -> const std::string* {
    const int l = mesh.face_label(f);
    return l < 0 ? nullptr : &key_of_label[static_cast<std::size_t>(l)];
  };
  std::map<std::string, std::vector<int>> found;
  std::map<std::string, std::vector<int>> vertices_of_key;
  for (auto fh : tri.faces()) {
    const std::string* k = face_key(fh.idx());
    if (!k) continue;
    for (auto vh : tri.fv_range(fh)) vertices_of_key[*k].push_back(vh.idx());
  }
  for (auto& [key_binding, verts] : vertices_of_key) {
    // A named reference to the binding: C++17 lambdas cannot capture structured bindings.
    const std::string& key = key_binding;
    std::sort(verts.begin(), verts.end());
    verts.erase(std::unique(verts.begin(), verts.end()), verts.end());
    for (const auto& part : connected_regions(mesh, verts)) {
      std::vector<char> in(static_cast<std::size_t>(n), 0);
      for (int v : part) in[v] = 1;
      // The border: part vertices on a face of another label (or of none).
      std::vector<int> border;
      for (int v : part) {
        for (auto fh : tri.vf_range(tri.vertex_handle(static_cast<unsigned>(v)))) {
          const std::string* k = face_key(fh.idx());
          if (!k || *k != key) {
            border.push_back(v);
            break;
          }
        }
      }
      const auto loops = connected_regions(mesh, border);
      // The label on the other side of each loop: the most common one among its outer faces.
      auto neighbour = [&](const std::vector<int>& loop) {
        std::map<std::string, int> votes;
        for (int v : loop) {
          for (auto fh : tri.vf_range(tri.vertex_handle(static_cast<unsigned>(v)))) {
            const std::string* k = face_key(fh.idx());
            if (k && *k != key) ++votes[*k];
          }
        }
        std::string best = "none";
        int count = 0;
        for (const auto& [k, c] : votes) {
          if (c > count) best = k, count = c;
        }
        return best;
      };
      if (loops.size() == 1) {
        const Paths p = dijkstra(mesh, loops[0], in);
        int tip = -1;
        for (int v : part) {
          if (std::isfinite(p.distance[v]) && (tip < 0 || p.distance[v] > p.distance[tip])) tip = v;
        }
        if (tip < 0 || p.distance[tip] <= 0.0) continue;
        const std::vector<int> path = trace(p, tip);  // loop ... tip
        found["tip:" + key].push_back(tip);
        found["loop:" + key + ">" + neighbour(loops[0])].push_back(path.front());
        found["along:" + key + ":1/3"].push_back(at_fraction(mesh, path, 1.0 / 3.0));
        found["along:" + key + ":2/3"].push_back(at_fraction(mesh, path, 2.0 / 3.0));
      } else if (loops.size() == 2) {
        std::string na = neighbour(loops[0]), nb = neighbour(loops[1]);
        if (na == nb) continue;  // the two ends cannot be told apart by name
        const Paths p = dijkstra(mesh, loops[0], in);
        int end = -1;
        for (int v : loops[1]) {
          if (std::isfinite(p.distance[v]) && (end < 0 || p.distance[v] < p.distance[end])) end = v;
        }
        if (end < 0) continue;
        const std::vector<int> path = trace(p, end);  // loop 0 ... loop 1
        found["loop:" + key + ">" + na].push_back(path.front());
        found["loop:" + key + ">" + nb].push_back(path.back());
        found["along:" + key + ":1/2"].push_back(at_fraction(mesh, path, 0.5));
      }
    }
  }
  std::vector<Landmark> out;
  for (auto& [name, verts] : found) out.push_back({name, std::move(verts)});
  return out;
}

}  // namespace graft::select
