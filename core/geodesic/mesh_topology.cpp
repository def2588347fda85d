#include "core/geodesic/mesh_topology.hpp"

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <string>

#include "core/util/error.hpp"

namespace graft::geodesic::detail {

void validate_faces(const Surface& surface) {
  const int n = surface.num_vertices();
  for (int f = 0; f < surface.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int v = surface.faces[f][k];
      if (v < 0 || v >= n)
        throw InputError("geodesic: face " + std::to_string(f) + " has vertex index " + std::to_string(v) +
                         " out of range (the surface has " + std::to_string(n) + " vertices)");
    }
}

void validate_sources(const std::vector<int>& sources, int num_vertices) {
  for (std::size_t i = 0; i < sources.size(); ++i)
    if (sources[i] < 0 || sources[i] >= num_vertices)
      throw InputError("geodesic: source " + std::to_string(i) + " is vertex " + std::to_string(sources[i]) +
                       ", out of range (the surface has " + std::to_string(num_vertices) + " vertices)");
}

FaceAdjacency build_face_adjacency(const Surface& surface) {
  const int nf = surface.num_faces();
  const auto n = static_cast<std::uint64_t>(surface.num_vertices());
  FaceAdjacency adj;
  adj.usable.assign(nf, 0);
  adj.boundary_vertex.assign(surface.num_vertices(), 0);
  struct Key {
    std::uint64_t edge;
    int code;
  };
  std::vector<Key> keys;
  keys.reserve(3 * static_cast<std::size_t>(nf));
  for (int f = 0; f < nf; ++f) {
    const Tri& t = surface.faces[f];
    if (t[0] == t[1] || t[1] == t[2] || t[2] == t[0]) {
      for (int v : t) adj.boundary_vertex[v] = 1;
      continue;
    }
    adj.usable[f] = 1;
    for (int k = 0; k < 3; ++k) {
      const auto a = static_cast<std::uint64_t>(t[k]), b = static_cast<std::uint64_t>(t[(k + 1) % 3]);
      keys.push_back({std::min(a, b) * n + std::max(a, b), 3 * f + k});
    }
  }
  std::sort(keys.begin(), keys.end(), [](const Key& x, const Key& y) {
    return x.edge != y.edge ? x.edge < y.edge : x.code < y.code;
  });
  std::vector<int> count(3 * static_cast<std::size_t>(nf), 0);
  for (std::size_t i = 0; i < keys.size();) {
    std::size_t j = i;
    while (j < keys.size() && keys[j].edge == keys[i].edge) ++j;
    const int faces_on_edge = static_cast<int>(j - i);
    if (faces_on_edge != 2) {
      const int code = keys[i].code;
      const Tri& t = surface.faces[code / 3];
      adj.boundary_vertex[t[code % 3]] = 1;
      adj.boundary_vertex[t[(code % 3 + 1) % 3]] = 1;
    }
    for (std::size_t a = i; a < j; ++a) count[keys[a].code] = faces_on_edge - 1;
    i = j;
  }
  adj.offset.assign(3 * static_cast<std::size_t>(nf) + 1, 0);
  for (std::size_t c = 0; c < count.size(); ++c) adj.offset[c + 1] = adj.offset[c] + count[c];
  adj.others.resize(adj.offset.back());
  std::vector<int> fill(adj.offset.begin(), adj.offset.end() - 1);
  for (std::size_t i = 0; i < keys.size();) {
    std::size_t j = i;
    while (j < keys.size() && keys[j].edge == keys[i].edge) ++j;
    for (std::size_t a = i; a < j; ++a)
      for (std::size_t b = i; b < j; ++b)
        if (a != b) adj.others[fill[keys[a].code]++] = keys[b].code;
    i = j;
  }
  return adj;
}

Components connected_components(const Surface& surface, const FaceAdjacency& adjacency) {
  const int n = surface.num_vertices();
  std::vector<int> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  std::vector<char> on_face(n, 0);
  for (int f = 0; f < surface.num_faces(); ++f) {
    if (!adjacency.usable[f]) continue;
    const Tri& t = surface.faces[f];
    for (int k = 0; k < 3; ++k) {
      on_face[t[k]] = 1;
      const int a = find(t[k]), b = find(t[(k + 1) % 3]);
      if (a != b) parent[a] = b;
    }
  }
  Components c;
  c.id.assign(n, -1);
  std::vector<int> root_id(n, -1);
  for (int v = 0; v < n; ++v) {
    if (!on_face[v]) continue;
    const int r = find(v);
    if (root_id[r] < 0) root_id[r] = c.count++;
    c.id[v] = root_id[r];
  }
  return c;
}

}  // namespace graft::geodesic::detail
