#include "core/mesh/topology.hpp"

#include <algorithm>
#include <deque>
#include <limits>

namespace graft {

std::vector<double> vertex_areas(const Mesh& mesh) {
  const TriMesh& tri = mesh.tri();
  std::vector<double> area(tri.n_vertices(), 0.0);
  for (auto fh : tri.faces()) {
    const double a = tri.calc_face_area(fh) / 3.0;
    for (auto vh : tri.fv_range(fh)) area[vh.idx()] += a;
  }
  return area;
}

double surface_area(const Mesh& mesh) {
  double total = 0.0;
  for (auto fh : mesh.tri().faces()) total += mesh.tri().calc_face_area(fh);
  return total;
}

std::vector<int> k_ring(const Mesh& mesh, const std::vector<int>& seeds, int k) {
  const TriMesh& tri = mesh.tri();
  std::vector<int> depth(tri.n_vertices(), -1);
  std::deque<int> queue;
  for (int s : seeds) {
    if (depth[s] < 0) {
      depth[s] = 0;
      queue.push_back(s);
    }
  }
  std::vector<int> ring;
  while (!queue.empty()) {
    const int v = queue.front();
    queue.pop_front();
    if (depth[v] >= k) continue;
    for (auto nh : tri.vv_range(TriMesh::VertexHandle(v))) {
      if (depth[nh.idx()] >= 0) continue;
      depth[nh.idx()] = depth[v] + 1;
      ring.push_back(nh.idx());
      queue.push_back(nh.idx());
    }
  }
  std::sort(ring.begin(), ring.end());
  return ring;
}

Components connected_components(const Mesh& mesh) {
  const TriMesh& tri = mesh.tri();
  Components c;
  c.of_vertex.assign(tri.n_vertices(), -1);
  std::vector<int> stack;
  for (int start = 0; start < static_cast<int>(tri.n_vertices()); ++start) {
    if (c.of_vertex[start] >= 0) continue;
    c.of_vertex[start] = c.count;
    stack.push_back(start);
    while (!stack.empty()) {
      const int v = stack.back();
      stack.pop_back();
      for (auto nh : tri.vv_range(TriMesh::VertexHandle(v))) {
        if (c.of_vertex[nh.idx()] < 0) {
          c.of_vertex[nh.idx()] = c.count;
          stack.push_back(nh.idx());
        }
      }
    }
    ++c.count;
  }
  return c;
}

std::vector<std::vector<int>> connected_regions(const Mesh& mesh, const std::vector<int>& vertices) {
  const TriMesh& tri = mesh.tri();
  std::vector<int> region(tri.n_vertices(), -2);  // -2: not in the set
  for (int v : vertices) region[v] = -1;
  std::vector<std::vector<int>> out;
  std::vector<int> stack;
  for (int start : vertices) {
    if (region[start] != -1) continue;
    const int id = static_cast<int>(out.size());
    out.emplace_back();
    region[start] = id;
    stack.push_back(start);
    while (!stack.empty()) {
      const int v = stack.back();
      stack.pop_back();
      out[id].push_back(v);
      for (auto nh : tri.vv_range(TriMesh::VertexHandle(v))) {
        if (region[nh.idx()] == -1) {
          region[nh.idx()] = id;
          stack.push_back(nh.idx());
        }
      }
    }
    std::sort(out[id].begin(), out[id].end());
  }
  return out;
}

std::vector<std::vector<int>> boundary_loops(const Mesh& mesh) {
  const TriMesh& tri = mesh.tri();
  std::vector<char> seen(tri.n_halfedges(), 0);
  std::vector<std::vector<int>> loops;
  for (auto heh : tri.halfedges()) {
    if (!tri.is_boundary(heh) || seen[heh.idx()]) continue;
    std::vector<int> loop;
    auto h = heh;
    do {
      seen[h.idx()] = 1;
      loop.push_back(tri.from_vertex_handle(h).idx());
      h = tri.next_halfedge_handle(h);
    } while (h != heh && !seen[h.idx()]);
    loops.push_back(std::move(loop));
  }
  return loops;
}

double mean_edge_length(const Mesh& mesh) {
  const TriMesh& tri = mesh.tri();
  if (tri.n_edges() == 0) return 0.0;
  double total = 0.0;
  for (auto eh : tri.edges()) total += tri.calc_edge_length(eh);
  return total / static_cast<double>(tri.n_edges());
}

double bounding_diagonal(const Mesh& mesh) {
  const TriMesh& tri = mesh.tri();
  if (tri.n_vertices() == 0) return 0.0;
  TriMesh::Point lo(std::numeric_limits<double>::max()), hi(-std::numeric_limits<double>::max());
  for (auto vh : tri.vertices()) {
    lo.minimize(tri.point(vh));
    hi.maximize(tri.point(vh));
  }
  return (hi - lo).norm();
}

}  // namespace graft
