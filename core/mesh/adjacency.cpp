#include "core/mesh/adjacency.hpp"

#include <algorithm>
#include <cstdint>
#include <numeric>

namespace graft {

Csr vertex_faces(const std::vector<Tri>& faces, int num_vertices) {
  Csr c;
  c.first.assign(static_cast<std::size_t>(num_vertices) + 1, 0);
  for (const Tri& t : faces) {
    for (int v : t) ++c.first[v + 1];
  }
  for (int v = 0; v < num_vertices; ++v) c.first[v + 1] += c.first[v];
  c.items.resize(c.first.back());
  std::vector<int> fill(c.first.begin(), c.first.end() - 1);
  for (int f = 0; f < static_cast<int>(faces.size()); ++f) {
    for (int v : faces[f]) c.items[fill[v]++] = f;
  }
  return c;
}

Csr vertex_neighbours(const std::vector<Tri>& faces, int num_vertices) {
  // Two candidates per corner, in walking order; then each row keeps the first of each value.
  Csr all;
  all.first.assign(static_cast<std::size_t>(num_vertices) + 1, 0);
  for (const Tri& t : faces) {
    for (int v : t) all.first[v + 1] += 2;
  }
  for (int v = 0; v < num_vertices; ++v) all.first[v + 1] += all.first[v];
  all.items.resize(all.first.back());
  std::vector<int> fill(all.first.begin(), all.first.end() - 1);
  for (const Tri& t : faces) {
    for (int k = 0; k < 3; ++k) {
      all.items[fill[t[k]]++] = t[(k + 1) % 3];
      all.items[fill[t[k]]++] = t[(k + 2) % 3];
    }
  }
  Csr c;
  c.first.assign(static_cast<std::size_t>(num_vertices) + 1, 0);
  c.items.reserve(all.items.size() / 2);
  std::vector<int> seen(num_vertices, -1);  // the last row a vertex was kept in
  for (int v = 0; v < num_vertices; ++v) {
    for (int w : all[v]) {
      if (seen[w] == v) continue;
      seen[w] = v;
      c.items.push_back(w);
    }
    c.first[v + 1] = static_cast<int>(c.items.size());
  }
  return c;
}

EdgeCorners edge_corners(const std::vector<Tri>& faces, int num_vertices) {
  const auto n = static_cast<std::uint64_t>(num_vertices);
  struct Key {
    std::uint64_t edge;
    int code;
  };
  std::vector<Key> keys;
  keys.reserve(3 * faces.size());
  for (int f = 0; f < static_cast<int>(faces.size()); ++f) {
    const Tri& t = faces[f];
    if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0]) continue;
    for (int k = 0; k < 3; ++k) {
      const auto a = static_cast<std::uint64_t>(t[k]), b = static_cast<std::uint64_t>(t[(k + 1) % 3]);
      keys.push_back({std::min(a, b) * n + std::max(a, b), 3 * f + k});
    }
  }
  std::sort(keys.begin(), keys.end(),
            [](const Key& x, const Key& y) { return x.edge != y.edge ? x.edge < y.edge : x.code < y.code; });
  EdgeCorners e;
  e.corners.items.reserve(keys.size());
  for (std::size_t i = 0; i < keys.size();) {
    std::size_t j = i;
    while (j < keys.size() && keys[j].edge == keys[i].edge) e.corners.items.push_back(keys[j++].code);
    e.ends.push_back({static_cast<int>(keys[i].edge / n), static_cast<int>(keys[i].edge % n)});
    e.corners.first.push_back(static_cast<int>(j));
    i = j;
  }
  return e;
}

DisjointSets::DisjointSets(int n) : parent_(n) { std::iota(parent_.begin(), parent_.end(), 0); }

int DisjointSets::find(int x) {
  while (parent_[x] != x) x = parent_[x] = parent_[parent_[x]];
  return x;
}

void DisjointSets::unite(int a, int b) {
  const int ra = find(a), rb = find(b);
  if (ra != rb) parent_[ra] = rb;
}

VertexComponents vertex_components(const std::vector<Tri>& faces, int num_vertices, const std::vector<char>* use) {
  DisjointSets sets(num_vertices);
  std::vector<char> on_face(num_vertices, 0);
  for (std::size_t f = 0; f < faces.size(); ++f) {
    if (use && !(*use)[f]) continue;
    const Tri& t = faces[f];
    for (int k = 0; k < 3; ++k) {
      on_face[t[k]] = 1;
      sets.unite(t[k], t[(k + 1) % 3]);
    }
  }
  VertexComponents c;
  c.id.assign(num_vertices, -1);
  std::vector<int> root_id(num_vertices, -1);
  for (int v = 0; v < num_vertices; ++v) {
    if (!on_face[v]) continue;
    const int r = sets.find(v);
    if (root_id[r] < 0) root_id[r] = c.count++;
    c.id[v] = root_id[r];
  }
  return c;
}

}  // namespace graft
