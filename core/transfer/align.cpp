#include "core/transfer/align.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <deque>
#include <limits>
#include <map>
#include <numeric>
#include <queue>
#include <string>
#include <unordered_map>

#include "core/mesh/topology.hpp"
#include "core/transfer/detail.hpp"
#include "core/transfer/region_fit.hpp"
#include "core/util/error.hpp"

namespace graft::transfer {

namespace detail {

namespace {
// A triangle's three halfedges, without a circulator.
std::array<TriMesh::HalfedgeHandle, 3> halfedges_of(const TriMesh& tri, int f) {
  const auto h0 = tri.halfedge_handle(TriMesh::FaceHandle(f));
  const auto h1 = tri.next_halfedge_handle(h0);
  return {h0, h1, tri.next_halfedge_handle(h1)};
}
// A triangle's vertices in fv_range order (the to-vertices of its halfedges from
// halfedge_handle on), without a circulator.
std::array<int, 3> face_vertices(const TriMesh& tri, int f) {
  const auto h = halfedges_of(tri, f);
  std::array<int, 3> v{tri.to_vertex_handle(h[0]).idx(), tri.to_vertex_handle(h[1]).idx(), tri.to_vertex_handle(h[2]).idx()};
  return v;
}
int find_root(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}
// Ascending, each once. Long lists of indices that are dense in their range (a face set's
// faces) are sorted through a bit per index of the range.
void sort_unique(std::vector<int>& v) {
  if (std::is_sorted(v.begin(), v.end())) {
    v.erase(std::unique(v.begin(), v.end()), v.end());
    return;
  }
  const auto [lo_it, hi_it] = std::minmax_element(v.begin(), v.end());
  const int lo = *lo_it;
  const std::size_t words = (static_cast<std::size_t>(*hi_it - lo) >> 6) + 1;
  if (v.size() < 64 || lo < 0 || words > 2 * v.size()) {
    std::sort(v.begin(), v.end());
    v.erase(std::unique(v.begin(), v.end()), v.end());
    return;
  }
  thread_local std::vector<std::uint64_t> bits;
  bits.assign(words, 0);
  for (int x : v) bits[static_cast<std::size_t>(x - lo) >> 6] |= std::uint64_t{1} << ((x - lo) & 63);
  v.clear();
  for (std::size_t w = 0; w < words; ++w) {
    for (std::uint64_t b = bits[w]; b != 0; b &= b - 1) {
      v.push_back(lo + static_cast<int>(w * 64) + __builtin_ctzll(b));
    }
  }
}

}  // namespace

std::vector<std::vector<int>> face_components(const Mesh& mesh, const std::vector<int>& faces, std::vector<int>* component) {
  const TriMesh& tri = mesh.tri();
  std::vector<int> sorted = faces;
  sort_unique(sorted);
  const int m = static_cast<int>(sorted.size());
  Scratch local(tri.n_faces());
  for (int i = 0; i < m; ++i) local.set(sorted[i], i);
  // Flood fill over edge neighbours in the set, started from the lowest unvisited face: the
  // components come out ordered by their first face; their faces are then listed ascending (as
  // a scan over all faces gives).
  std::vector<int> comp(m, -1), stack, size;
  int n = 0;
  for (int i = 0; i < m; ++i) {
    if (comp[i] >= 0) continue;
    comp[i] = n;
    stack.assign(1, i);
    int count = 0;
    while (!stack.empty()) {
      const int j = stack.back();
      stack.pop_back();
      ++count;
      for (auto heh : halfedges_of(tri, sorted[j])) {
        const auto g = tri.opposite_face_handle(heh);
        if (!g.is_valid()) continue;
        const int k = local[g.idx()];
        if (k >= 0 && comp[k] < 0) {
          comp[k] = n;
          stack.push_back(k);
        }
      }
    }
    size.push_back(count);
    ++n;
  }
  std::vector<std::vector<int>> out(n);
  for (int c = 0; c < n; ++c) out[c].reserve(size[c]);
  for (int i = 0; i < m; ++i) out[comp[i]].push_back(sorted[i]);
  if (component) *component = std::move(comp);
  return out;
}

std::vector<std::vector<int>> face_components(const Mesh& mesh, const std::vector<char>& in) {
  std::vector<int> faces;
  for (int f = 0; f < static_cast<int>(in.size()); ++f) {
    if (in[f]) faces.push_back(f);
  }
  return face_components(mesh, faces);
}

namespace {

// The unmarked pieces (edge-connected faces outside `in`) next to the marked faces, of which
// every one but the largest of each connected component of the mesh is returned (to be
// absorbed). Only the neighbourhood is visited: the pieces are flooded from the faces beside
// the marked set one face per piece and round; a piece still growing has at least as many faces
// as it has claimed, so the flood stops once every component has at most one growing piece,
// larger than each finished one. Components are told apart by joining marked faces with their
// edge neighbours (marked or the piece beside them): on a manifold mesh every piece of a
// component with marked faces borders a marked face. `seeds`: the marked faces that may have an
// unmarked edge neighbour (every such face, others allowed), in the order of the marked set's
// list (the floods are numbered as a walk over the whole list would number them).
std::vector<int> enclosed_pieces(const TriMesh& tri, const std::vector<char>& in, const std::vector<int>& seeds) {
  std::vector<int> out;
  Scratch owner(tri.n_faces());  // unmarked face -> the flood that claimed it
  std::vector<int> flood_parent;
  struct Flood {
    std::vector<int> queue;  // faces claimed, not yet expanded (from `head`)
    std::size_t head = 0;
    std::vector<int> faces;  // every face claimed
    bool growing() const { return head < queue.size(); }
  };
  std::vector<Flood> floods;
  auto flood_root = [&](int k) { return find_root(flood_parent, k); };
  for (int f : seeds) {
    for (auto heh : halfedges_of(tri, f)) {
      const auto g = tri.opposite_face_handle(heh);
      if (!g.is_valid() || in[g.idx()] || owner[g.idx()] >= 0) continue;
      const int k = static_cast<int>(floods.size());
      owner.set(g.idx(), k);
      floods.emplace_back();
      floods[k].queue.push_back(g.idx());
      floods[k].faces.push_back(g.idx());
      flood_parent.push_back(k);
    }
  }
  if (floods.empty()) return out;
  // Mesh components, told apart only when needed (several pieces that do not meet): floods
  // beside one edge-connected piece of the marked faces are on one component, as are merged
  // floods. Each marked piece beside a flood holds a seed; its faces are walked once.
  std::vector<int> group_parent;  // per flood
  auto find_groups = [&] {
    group_parent.resize(floods.size());
    std::iota(group_parent.begin(), group_parent.end(), 0);
    for (int k = 0; k < static_cast<int>(floods.size()); ++k) {
      group_parent[find_root(group_parent, k)] = find_root(group_parent, flood_root(k));
    }
    Scratch visited(tri.n_faces());
    std::vector<int> stack;
    for (int s : seeds) {
      if (visited[s] >= 0) continue;
      visited.set(s, 1);
      stack.assign(1, s);
      int first = -1;  // a flood beside this marked piece
      while (!stack.empty()) {
        const int f = stack.back();
        stack.pop_back();
        for (auto heh : halfedges_of(tri, f)) {
          const auto g = tri.opposite_face_handle(heh);
          if (!g.is_valid()) continue;
          if (in[g.idx()]) {
            if (visited[g.idx()] < 0) {
              visited.set(g.idx(), 1);
              stack.push_back(g.idx());
            }
            continue;
          }
          if (owner[g.idx()] < 0) continue;  // not reached by a flood yet (a call mid-way)
          const int k = find_root(group_parent, flood_root(owner[g.idx()]));
          if (first < 0) {
            first = k;
          } else {
            group_parent[k] = find_root(group_parent, first);
          }
        }
      }
    }
  };
  auto group_of = [&](int k) { return group_parent.empty() ? 0 : find_root(group_parent, k); };
  auto merge = [&](int a, int b) {  // roots
    if (floods[a].faces.size() < floods[b].faces.size()) std::swap(a, b);
    Flood& fa = floods[a];
    Flood& fb = floods[b];
    fa.queue.insert(fa.queue.end(), fb.queue.begin() + static_cast<long>(fb.head), fb.queue.end());
    fa.faces.insert(fa.faces.end(), fb.faces.begin(), fb.faces.end());
    fb = Flood();
    flood_parent[b] = a;
    if (!group_parent.empty()) group_parent[find_root(group_parent, b)] = find_root(group_parent, a);
    return a;
  };
  struct Tally {
    int growing = 0;
    std::size_t claimed = 0, finished = 0;
  };
  std::map<int, Tally> tally;  // group -> growing floods, claimed by the growing one, largest finished
  for (int round = 0;; ++round) {
    // Stop when each component has at most one growing piece, larger than its finished ones.
    tally.clear();
    for (int k = 0; k < static_cast<int>(floods.size()); ++k) {
      if (flood_root(k) != k) continue;
      Tally& t = tally[group_of(k)];
      if (floods[k].growing()) {
        ++t.growing;
        t.claimed = floods[k].faces.size();
      } else {
        t.finished = std::max(t.finished, floods[k].faces.size());
      }
    }
    bool done = true, several = false;
    for (const auto& [g, t] : tally) {
      several = several || t.growing > 1;
      if (t.growing > 1 || (t.growing == 1 && t.claimed <= t.finished)) done = false;
    }
    if (done) break;
    // Growing pieces that have not met after a while may lie on different components.
    if (several && group_parent.empty() && round >= 16) find_groups();
    for (int k = 0; k < static_cast<int>(floods.size()); ++k) {
      if (flood_root(k) != k || !floods[k].growing()) continue;
      int r = k;
      const int f = floods[r].queue[floods[r].head++];
      for (auto heh : halfedges_of(tri, f)) {
        const auto g = tri.opposite_face_handle(heh);
        if (!g.is_valid() || in[g.idx()]) continue;
        const int t = owner[g.idx()];
        if (t < 0) {
          owner.set(g.idx(), r);
          floods[r].queue.push_back(g.idx());
          floods[r].faces.push_back(g.idx());
        } else {
          const int other = flood_root(t);
          if (other != r) r = merge(r, other);
        }
      }
    }
  }
  int roots = 0;
  for (int k = 0; k < static_cast<int>(floods.size()); ++k) roots += flood_root(k) == k;
  if (roots <= 1) return out;
  // Again now that every flood is finished: a call mid-way saw only the faces reached by then.
  find_groups();
  // Per component: the growing piece stays; with none growing, the largest finished one (the
  // first by face index on a tie, as a scan over all faces would pick).
  std::map<int, int> keep;  // group -> flood root kept
  for (int k = 0; k < static_cast<int>(floods.size()); ++k) {
    if (flood_root(k) != k) continue;
    std::sort(floods[k].faces.begin(), floods[k].faces.end());
  }
  for (int k = 0; k < static_cast<int>(floods.size()); ++k) {
    if (flood_root(k) != k) continue;
    const Flood& f = floods[k];
    auto it = keep.find(group_of(k));
    if (it == keep.end()) {
      keep.emplace(group_of(k), k);
      continue;
    }
    const Flood& b = floods[it->second];
    bool better;
    if (f.growing() != b.growing()) {
      better = f.growing();
    } else {
      better = f.faces.size() > b.faces.size() || (f.faces.size() == b.faces.size() && f.faces[0] < b.faces[0]);
    }
    if (better) it->second = k;
  }
  for (int k = 0; k < static_cast<int>(floods.size()); ++k) {
    if (flood_root(k) != k || keep.at(group_of(k)) == k) continue;
    out.insert(out.end(), floods[k].faces.begin(), floods[k].faces.end());
  }
  return out;
}

}  // namespace

void clean_face_set(const Mesh& mesh, std::vector<char>& in, std::vector<int>& members, bool grow) {
  const TriMesh& tri = mesh.tri();
  const char target = grow ? 1 : 0;
  std::vector<int> border, near, state, seeds;
  // Per marked face, its place in `members` (a face's first place; refreshed with `members`).
  Scratch place(tri.n_faces());
  // The marked faces, each once (a face may have left and come back). Needed only after a face
  // left the set: faces join it (and `members`) only when they were out of it, and `members`
  // starts as every marked face, each once.
  bool stale = false;
  for (std::size_t k = 0; k < members.size(); ++k) place.set(members[k], static_cast<int>(k));
  auto refresh = [&] {
    if (!stale) return;
    stale = false;
    Scratch seen(tri.n_faces());
    std::size_t k = 0;
    for (int f : members) {
      if (!in[f] || seen[f] >= 0) continue;
      seen.set(f, 1);
      place.set(f, static_cast<int>(k));
      members[k++] = f;
    }
    members.resize(k);
  };
  auto join = [&](int f) {
    place.set(f, static_cast<int>(members.size()));
    members.push_back(f);
  };
  auto marked = [&](TriMesh::FaceHandle f) { return f.is_valid() && in[f.idx()]; };
  // Border vertices: the ends of edges with a marked face on one side only (an open edge counts
  // as unmarked). Found once from the marked faces, then kept up to date from the faces that
  // changed: only their vertices can join or leave the border.
  std::vector<int> changed_faces;
  auto on_border = [&](int v) {
    const auto start = tri.halfedge_handle(TriMesh::VertexHandle(v));
    if (!start.is_valid()) return false;
    auto h = start;
    do {
      if (marked(tri.face_handle(h)) != marked(tri.opposite_face_handle(h))) return true;
      h = tri.next_halfedge_handle(tri.opposite_halfedge_handle(h));
    } while (h != start);
    return false;
  };
  auto update_border = [&] {
    if (changed_faces.empty()) return;
    for (int f : changed_faces) {
      for (int v : face_vertices(tri, f)) border.push_back(v);
    }
    changed_faces.clear();
    sort_unique(border);
    border.erase(std::remove_if(border.begin(), border.end(), [&](int v) { return !on_border(v); }), border.end());
  };
  auto set_face = [&](int f, char value) {
    in[f] = value;
    changed_faces.push_back(f);
  };
  refresh();
  {
    Scratch seen(tri.n_vertices());
    for (int f : members) {
      for (auto heh : halfedges_of(tri, f)) {
        if (marked(tri.opposite_face_handle(heh))) continue;
        for (int v : {tri.from_vertex_handle(heh).idx(), tri.to_vertex_handle(heh).idx()}) {
          if (seen[v] < 0) {
            seen.set(v, 1);
            border.push_back(v);
          }
        }
      }
    }
    std::sort(border.begin(), border.end());
  }
  // The enclosed pieces are looked for again only when the set changed since the last look.
  bool unseen = true;
  for (bool changed = true; changed;) {
    changed = false;
    refresh();
    update_border();
    // Only vertices on the border between the two sets can be pinched or carry an ear.
    // Pinched vertices: `in` forms several fans around them.
    const std::vector<int> checked = border;
    for (int v : checked) {
      const auto vh = TriMesh::VertexHandle(v);
      state.clear();
      for (auto heh : tri.voh_range(vh)) state.push_back(marked(tri.face_handle(heh)) ? 1 : 0);
      int arcs = 0;
      for (std::size_t k = 0; k < state.size(); ++k) arcs += state[k] == 1 && state[(k + 1) % state.size()] == 0;
      if (arcs <= 1) continue;
      for (auto fh : tri.vf_range(vh)) {
        if (in[fh.idx()] != target) {
          set_face(fh.idx(), target);
          if (target) join(fh.idx());
          stale = stale || !target;
          changed = true;
        }
      }
    }
    // Ears: a face beside the border with two or three edges on it.
    near.clear();
    for (int v : checked) {
      for (auto fh : tri.vf_range(TriMesh::VertexHandle(v))) near.push_back(fh.idx());
    }
    sort_unique(near);
    for (int f : near) {
      if (in[f] == target) continue;
      int across = 0;
      for (auto heh : halfedges_of(tri, f)) {
        const auto g = tri.opposite_face_handle(heh);
        const char other = g.is_valid() ? in[g.idx()] : 0;
        across += other != in[f];
      }
      if (across >= 2) {
        set_face(f, target);
        if (target) join(f);
        stale = stale || !target;
        changed = true;
      }
    }
    // Enclosed pieces: of the unmarked faces, only the largest piece of each mesh component stays.
    if (!changed && !unseen) break;
    refresh();
    update_border();
    // The marked faces with an unmarked edge neighbour touch the border: the floods start from
    // the marked faces around border vertices, in `members` order.
    seeds.clear();
    for (int v : border) {
      for (auto fh : tri.vf_range(TriMesh::VertexHandle(v))) {
        if (in[fh.idx()]) seeds.push_back(place[fh.idx()]);
      }
    }
    sort_unique(seeds);
    for (int& k : seeds) k = members[k];
    unseen = false;
    for (int f : enclosed_pieces(tri, in, seeds)) {
      set_face(f, 1);
      join(f);
      changed = true;
      unseen = true;
    }
  }
  sort_unique(members);
}

void clean_face_set(const Mesh& mesh, std::vector<char>& in, bool grow) {
  std::vector<int> members;
  for (int f = 0; f < static_cast<int>(in.size()); ++f) {
    if (in[f]) members.push_back(f);
  }
  clean_face_set(mesh, in, members, grow);
}

Mesh sub_mesh(const Mesh& mesh, const std::vector<int>& faces, std::vector<int>* source) {
  const TriMesh& tri = mesh.tri();
  std::vector<int> local(tri.n_vertices(), -1);
  Surface s;
  std::vector<int> src;
  for (int f : faces) {
    Tri t{};
    int k = 0;
    for (auto vh : tri.fv_range(TriMesh::FaceHandle(f))) {
      int& l = local[vh.idx()];
      if (l < 0) {
        l = static_cast<int>(src.size());
        src.push_back(vh.idx());
        const auto& p = tri.point(vh);
        s.vertices.emplace_back(p[0], p[1], p[2]);
      }
      t[k++] = l;
    }
    s.faces.push_back(t);
  }
  Mesh out = Mesh::from_surface(s, mesh.origin);
  if (mesh.has_labels()) {
    Labels labels;
    labels.names = mesh.label_names();
    for (int f : faces) labels.face.push_back(mesh.face_label(f));
    out.set_labels(labels);
  }
  if (source) *source = std::move(src);
  return out;
}

void edge_dijkstra(const Mesh& mesh, const std::vector<int>& sources, std::vector<double>& dist,
                   std::vector<int>& nearest, double limit) {
  const TriMesh& tri = mesh.tri();
  dist.assign(tri.n_vertices(), std::numeric_limits<double>::infinity());
  nearest.assign(tri.n_vertices(), -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
  for (int i = 0; i < static_cast<int>(sources.size()); ++i) {
    dist[sources[i]] = 0.0;
    nearest[sources[i]] = i;
    queue.push({0.0, sources[i]});
  }
  while (!queue.empty()) {
    const auto [d, v] = queue.top();
    queue.pop();
    if (d > dist[v] || d > limit) continue;
    const auto vh = TriMesh::VertexHandle(v);
    for (auto heh : tri.voh_range(vh)) {
      const int w = tri.to_vertex_handle(heh).idx();
      const double nd = d + tri.calc_edge_length(heh);
      if (nd < dist[w]) {
        dist[w] = nd;
        nearest[w] = nearest[v];
        queue.push({nd, w});
      }
    }
  }
}

std::vector<int> rings_from(const Mesh& mesh, const std::vector<int>& loop) {
  const TriMesh& tri = mesh.tri();
  std::vector<int> ring(tri.n_vertices(), -1);
  std::deque<int> queue;
  for (int v : loop) {
    ring[v] = 0;
    queue.push_back(v);
  }
  while (!queue.empty()) {
    const int v = queue.front();
    queue.pop_front();
    for (auto w : tri.vv_range(TriMesh::VertexHandle(v))) {
      if (ring[w.idx()] >= 0) continue;
      ring[w.idx()] = ring[v] + 1;
      queue.push_back(w.idx());
    }
  }
  return ring;
}

}  // namespace detail

namespace {

Vec3 point(const TriMesh& tri, int v) {
  const auto& p = tri.point(TriMesh::VertexHandle(v));
  return {p[0], p[1], p[2]};
}

// A triangle's area and centroid, from its vertices (in face_vertices order).
inline void triangle_area_centroid(const TriMesh& tri, const std::array<int, 3>& v, double& area, Vec3& centroid) {
  const Vec3 p[3] = {point(tri, v[0]), point(tri, v[1]), point(tri, v[2])};
  area = 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).norm();
  centroid = (p[0] + p[1] + p[2]) / 3.0;
}

Vec3 mean_of(const std::vector<Vec3>& pts) {
  Vec3 c = Vec3::Zero();
  for (const auto& p : pts) c += p;
  return pts.empty() ? c : Vec3(c / static_cast<double>(pts.size()));
}

Similarity from_matrix(const Eigen::Matrix4d& m) {
  Similarity s;
  const Eigen::Matrix3d a = m.topLeftCorner<3, 3>();
  s.scale = std::cbrt(std::max(a.determinant(), 1e-300));
  s.rotation = a / s.scale;
  s.translation = m.topRightCorner<3, 1>();
  return s;
}

}  // namespace

Features compute_features(const Mesh& mesh, const Eigen::MatrixXd& descriptor) {
  const TriMesh& tri = mesh.tri();
  const int n = mesh.num_vertices();
  if (descriptor.rows() != n) {
    throw InputError(mesh.origin + ": descriptor has " + std::to_string(descriptor.rows()) + " rows for " +
                     std::to_string(n) + " vertices");
  }
  Features f;
  f.descriptor = &descriptor;
  f.position.resize(n);
  f.normal.assign(n, Vec3::Zero());
  f.curvature.assign(n, 0.0);
  for (int v = 0; v < n; ++v) f.position[v] = point(tri, v);
  std::vector<double> angle(n, 0.0), area(n, 0.0);
  for (auto fh : tri.faces()) {
    int idx[3];
    int k = 0;
    for (auto vh : tri.fv_range(fh)) idx[k++] = vh.idx();
    const Vec3 cross = (f.position[idx[1]] - f.position[idx[0]]).cross(f.position[idx[2]] - f.position[idx[0]]);
    for (int j = 0; j < 3; ++j) {
      const int v = idx[j];
      f.normal[v] += cross;  // |cross| = twice the area: area weighting
      area[v] += cross.norm() / 6.0;
      const Vec3 a = f.position[idx[(j + 1) % 3]] - f.position[v];
      const Vec3 b = f.position[idx[(j + 2) % 3]] - f.position[v];
      angle[v] += std::atan2(a.cross(b).norm(), a.dot(b));
    }
  }
  for (int v = 0; v < n; ++v) {
    const double len = f.normal[v].norm();
    if (len > 0) f.normal[v] /= len;
    const double full = tri.is_boundary(TriMesh::VertexHandle(v)) ? M_PI : 2.0 * M_PI;
    f.curvature[v] = area[v] > 0 ? (full - angle[v]) / area[v] : 0.0;
  }
  return f;
}

double descriptor_distance(const Eigen::MatrixXd& a, int ra, const Eigen::MatrixXd& b, int rb) {
  double sum = 0.0;
  for (Eigen::Index c = 0; c < a.cols(); ++c) {
    const double x = a(ra, c), y = b(rb, c);
    if (std::isfinite(x) && std::isfinite(y)) sum += (x - y) * (x - y);
  }
  return std::sqrt(sum);
}

double match_cost(const MatchWeights& w, double radius, const Features& fa, int a, const Vec3& pa, const Vec3& na,
                  const Features& fb, int b, const Vec3& pb, const Vec3& nb) {
  double cost = 0.0;
  if (w.position != 0) cost += w.position * (pa - pb).norm() / radius;
  if (w.normal != 0) cost += w.normal * std::acos(std::clamp(na.dot(nb), -1.0, 1.0)) / M_PI;
  if (w.curvature != 0) cost += w.curvature * std::abs(fa.curvature[a] - fb.curvature[b]) * radius * radius;
  if (w.semantic != 0) cost += w.semantic * descriptor_distance(*fa.descriptor, a, *fb.descriptor, b);
  return cost;
}

namespace detail {

std::vector<int> compaction(int n, const std::vector<int>& deleted) {
  const int nk = n - static_cast<int>(deleted.size());
  std::vector<int> out(nk);
  std::iota(out.begin(), out.end(), 0);
  // OpenMesh's garbage collection: the first deleted slot takes the last kept element, and so on.
  auto d_back = deleted.rbegin();
  int last = n - 1;
  for (int slot : deleted) {
    if (slot >= nk) break;
    while (d_back != deleted.rend() && *d_back == last) {
      ++d_back;
      --last;
    }
    out[slot] = last--;
  }
  return out;
}

int compacted_index(int n, const std::vector<int>& deleted, int old) {
  const int nk = n - static_cast<int>(deleted.size());
  if (old < nk) return old;
  // Kept elements above `old`, counted from the back, pick the deleted slot below nk.
  const auto above = deleted.end() - std::upper_bound(deleted.begin(), deleted.end(), old);
  const int rank = (n - 1 - old) - static_cast<int>(above);
  return deleted[rank];
}

KeptNumbering kept_numbering(const Cut& cut) {
  const Mesh& input = *cut.input;
  const TriMesh& tri = input.tri();
  KeptNumbering k;
  k.faces = compaction(input.num_faces(), cut.removed_faces);
  k.edges = compaction(static_cast<int>(tri.n_edges()), cut.removed_edges);
  k.vertex.assign(input.num_vertices(), -1);
  for (int v = 0; v < static_cast<int>(cut.source.size()); ++v) k.vertex[cut.source[v]] = v;
  return k;
}

}  // namespace detail

Mesh kept_mesh(const Cut& cut) {
  const Mesh& input = *cut.input;
  const TriMesh& tri = input.tri();
  const auto k = detail::kept_numbering(cut);
  Surface s;
  s.vertices.reserve(cut.source.size());
  for (int v : cut.source) s.vertices.push_back(point(tri, v));
  s.faces.reserve(k.faces.size());
  Labels labels;
  labels.names = input.label_names();
  for (int f : k.faces) {
    Tri t{};
    int j = 0;
    for (auto vh : tri.fv_range(TriMesh::FaceHandle(f))) t[j++] = k.vertex[vh.idx()];
    s.faces.push_back(t);
    if (input.has_labels()) labels.face.push_back(input.face_label(f));
  }
  Mesh out = Mesh::from_surface(s, input.origin);
  if (input.has_labels()) out.set_labels(labels);
  return out;
}

Cut cut_selection(const Mesh& input, const std::vector<int>& selection) {
  const TriMesh& tri = input.tri();
  if (selection.empty()) throw InputError(input.origin + ": the selection is empty");
  for (int v : selection) {
    if (v < 0 || v >= input.num_vertices()) {
      throw InputError(input.origin + ": selected vertex " + std::to_string(v) + " does not exist");
    }
  }
  Cut cut;
  cut.input = &input;
  std::vector<char>& gone = cut.removed;
  gone.assign(tri.n_faces(), 0);
  std::vector<int> members;
  for (int v : selection) {
    for (auto fh : tri.vf_range(TriMesh::VertexHandle(v))) {
      if (!gone[fh.idx()]) {
        gone[fh.idx()] = 1;
        members.push_back(fh.idx());
      }
    }
  }
  detail::clean_face_set(input, gone, members, /*grow=*/true);
  if (members.empty()) throw InputError(input.origin + ": the selection removes no face");
  // Removed pieces (edge-connected). Every piece must border a kept face: a part needs a rim to
  // be attached to (a piece with no kept face beside it is a whole connected component).
  // `members` is ascending: piece_of[i] is the piece of members[i].
  std::vector<int> piece_of;
  const auto pieces = detail::face_components(input, members, &piece_of);
  auto piece_of_face = [&](int f) {
    const auto it = std::lower_bound(members.begin(), members.end(), f);
    return it != members.end() && *it == f ? piece_of[it - members.begin()] : -1;
  };
  const int m = static_cast<int>(members.size());
  // Boundary halfedges of the kept part: a removed face's halfedges with a kept face opposite.
  // The kept part numbers vertices, edges and faces as OpenMesh's garbage collection after
  // deleting the removed faces would (the loops start where a scan over its halfedges would).
  std::vector<int> dead_edges;
  std::vector<int> rim;  // boundary halfedges (input indices)
  std::vector<int> rim_piece_count(pieces.size(), 0);
  for (int i = 0; i < m; ++i) {
    const int f = members[i];
    for (auto heh : detail::halfedges_of(tri, f)) {
      const auto g = tri.opposite_face_handle(heh);
      if (g.is_valid() && gone[g.idx()]) {
        if (g.idx() < f) dead_edges.push_back(tri.edge_handle(heh).idx());
      } else {
        rim.push_back(heh.idx());
        rim_piece_count[piece_of[i]]++;
      }
    }
  }
  detail::sort_unique(dead_edges);
  // Removed vertices: those of removed faces not on a kept edge. The same pass refuses a
  // selection touching the open border (first such vertex in face order) and sums each piece's
  // area and centroid (its faces ascending).
  std::vector<int> dead_vertices;
  std::vector<double> piece_area(pieces.size(), 0.0);
  std::vector<Vec3> piece_centroid(pieces.size(), Vec3::Zero());
  {
    detail::Scratch mark(tri.n_vertices());
    for (int h : rim) mark.set(tri.from_vertex_handle(TriMesh::HalfedgeHandle(h)).idx(), 1);
    for (int i = 0; i < m; ++i) {
      const int f = members[i];
      const auto fv = detail::face_vertices(tri, f);
      for (int v : fv) {
        if (tri.is_boundary(TriMesh::VertexHandle(v))) {
          throw InputError(input.origin + ": the selection touches the mesh boundary at vertex " + std::to_string(v) +
                           "; the hole would merge with it (select away from open borders)");
        }
        if (mark[v] >= 0) continue;
        mark.set(v, 0);
        dead_vertices.push_back(v);
      }
      double a;
      Vec3 c;
      triangle_area_centroid(tri, fv, a, c);
      piece_area[piece_of[i]] += a;
      piece_centroid[piece_of[i]] += a * c;
    }
    detail::sort_unique(dead_vertices);
  }
  for (int p = 0; p < static_cast<int>(pieces.size()); ++p) {
    if (rim_piece_count[p] > 0) continue;
    throw InputError(input.origin + (static_cast<int>(pieces[p].size()) == input.num_faces()
                                         ? std::string(": the selection covers the whole mesh")
                                         : ": the selection covers a whole connected component") +
                     "; there is no rim left to attach the new part to");
  }
  cut.removed_faces = members;
  cut.removed_edges = dead_edges;
  cut.source = detail::compaction(input.num_vertices(), dead_vertices);
  const int nv = input.num_vertices(), ne = static_cast<int>(tri.n_edges());
  auto kept_vertex = [&](int v) { return detail::compacted_index(nv, dead_vertices, v); };
  auto kept_halfedge = [&](int h) { return 2 * detail::compacted_index(ne, dead_edges, h / 2) + (h & 1); };
  std::vector<std::pair<int, int>> order;  // (kept halfedge, input halfedge)
  for (int h : rim) order.emplace_back(kept_halfedge(h), h);
  std::sort(order.begin(), order.end());
  std::unordered_map<int, char> seen;
  seen.reserve(rim.size());
  // The next boundary halfedge after h: out of to(h), removed face on it, kept face opposite.
  auto next_rim = [&](TriMesh::HalfedgeHandle h) -> TriMesh::HalfedgeHandle {
    const auto v = tri.to_vertex_handle(h);
    for (auto g : tri.voh_range(v)) {
      const auto fg = tri.face_handle(g), fo = tri.opposite_face_handle(g);
      if (fg.is_valid() && gone[fg.idx()] && fo.is_valid() && !gone[fo.idx()]) return g;
    }
    return TriMesh::HalfedgeHandle();
  };
  std::vector<int> hole_of_piece(pieces.size(), -1);
  for (const auto& [kh, start] : order) {
    if (seen.count(start)) continue;
    std::vector<int> loop;
    auto h = TriMesh::HalfedgeHandle(start);
    do {
      seen.emplace(h.idx(), 1);
      loop.push_back(kept_vertex(tri.from_vertex_handle(h).idx()));
      h = next_rim(h);
    } while (h.is_valid() && h.idx() != start && !seen.count(h.idx()));
    const auto vh = TriMesh::VertexHandle(cut.source[loop[0]]);
    int piece = -1;
    for (auto fh : tri.vf_range(vh)) {
      if (gone[fh.idx()]) piece = piece_of_face(fh.idx());
    }
    if (piece < 0) continue;
    if (hole_of_piece[piece] >= 0) {
      // Edge-connected pieces meeting at a vertex would have been merged by the cleaning; this
      // is a selection that is not a disk (a band around a handle).
      throw InputError(input.origin + ": a connected component of the selection (near vertex " +
                       std::to_string(vh.idx()) + ") leaves a hole with several boundary loops; select disk-like regions");
    }
    hole_of_piece[piece] = static_cast<int>(cut.holes.size());
    Hole hole;
    hole.loop = std::move(loop);
    hole.faces = pieces[piece];
    hole.area = piece_area[piece];
    hole.centroid = piece_centroid[piece];
    if (hole.area > 0) hole.centroid /= hole.area;
    cut.holes.push_back(std::move(hole));
  }
  // Pieces touching each other only through a vertex share a loop: merge their faces.
  for (int p = 0; p < static_cast<int>(pieces.size()); ++p) {
    if (hole_of_piece[p] >= 0) continue;
    // Find the hole whose loop borders this piece.
    for (int f : pieces[p]) {
      for (auto vh : tri.fv_range(TriMesh::FaceHandle(f))) {
        for (auto fh : tri.vf_range(vh)) {
          const int q = gone[fh.idx()] ? piece_of_face(fh.idx()) : -1;
          if (q >= 0 && hole_of_piece[q] >= 0 && hole_of_piece[p] < 0) {
            hole_of_piece[p] = hole_of_piece[q];
            Hole& h = cut.holes[hole_of_piece[q]];
            for (int g : pieces[p]) h.faces.push_back(g);
          }
        }
      }
    }
  }
  if (cut.holes.empty()) throw InputError(input.origin + ": the selection removes no face");
  return cut;
}

std::vector<Patch> extract_patches(const Mesh& target, const std::vector<int>& region, int min_faces) {
  const TriMesh& tri = target.tri();
  if (region.empty()) throw InputError(target.origin + ": the target region is empty (no part of it matches the selection)");
  std::vector<char> inside(tri.n_vertices(), 0);
  for (int v : region) {
    if (v < 0 || v >= target.num_vertices()) {
      throw InputError(target.origin + ": region vertex " + std::to_string(v) + " does not exist");
    }
    inside[v] = 1;
  }
  // The faces with every vertex in the region: found from the region's vertices.
  std::vector<char> in(tri.n_faces(), 0);
  std::vector<int> members;
  for (int v : region) {
    for (auto fh : tri.vf_range(TriMesh::VertexHandle(v))) {
      if (in[fh.idx()]) continue;
      bool all = true;
      for (auto h : detail::halfedges_of(tri, fh.idx())) all = all && inside[tri.to_vertex_handle(h).idx()];
      if (all) {
        in[fh.idx()] = 1;
        members.push_back(fh.idx());
      }
    }
  }
  detail::clean_face_set(target, in, members, /*grow=*/false);
  std::vector<Patch> patches;
  for (auto& faces : detail::face_components(target, members)) {
    if (static_cast<int>(faces.size()) < min_faces) continue;
    Patch p;
    p.target = &target;
    // Vertices numbered by first use, edges by first use as OpenMesh's add_face creates them
    // (what sub_mesh would build): the loop starts where boundary_loops on that mesh starts.
    detail::Scratch local(tri.n_vertices()), edge_no(tri.n_edges()), mine(tri.n_faces());
    for (int f : faces) mine.set(f, 1);
    std::vector<std::pair<int, int>> rim;  // (patch boundary halfedge index, target halfedge inside)
    int edges = 0;
    for (int f : faces) {
      // t: the face's vertices in face_vertices order, the to-vertices of hs; the halfedge out of
      // t[i] is hs[i + 1].
      const auto hs = detail::halfedges_of(tri, f);
      Tri t{};
      for (int k = 0; k < 3; ++k) {
        const int v = tri.to_vertex_handle(hs[k]).idx();
        if (local[v] < 0) {
          local.set(v, static_cast<int>(p.source.size()));
          p.source.push_back(v);
        }
        t[k] = v;
      }
      for (int i = 0; i < 3; ++i) {
        const TriMesh::HalfedgeHandle h = hs[(i + 1) % 3];
        const int e = tri.edge_handle(h).idx();
        if (edge_no[e] >= 0) continue;
        edge_no.set(e, edges++);
        const auto g = tri.opposite_face_handle(h);
        if (!g.is_valid() || mine[g.idx()] < 0) rim.emplace_back(2 * edge_no[e] + 1, h.idx());
      }
      p.tris.push_back({local[t[0]], local[t[1]], local[t[2]]});
      double a;
      Vec3 c;
      triangle_area_centroid(tri, t, a, c);
      p.area += a;
      p.centroid += a * c;
    }
    p.faces = faces;
    std::sort(rim.begin(), rim.end());
    // The next boundary halfedge after the one opposite h: the patch halfedge into from(h) whose
    // opposite leaves the patch.
    auto next_rim = [&](TriMesh::HalfedgeHandle h) -> TriMesh::HalfedgeHandle {
      const auto v = tri.from_vertex_handle(h);
      for (auto g : tri.vih_range(v)) {
        const auto fg = tri.face_handle(g), fo = tri.opposite_face_handle(g);
        if (fg.is_valid() && mine[fg.idx()] >= 0 && (!fo.is_valid() || mine[fo.idx()] < 0)) return g;
      }
      return TriMesh::HalfedgeHandle();
    };
    std::vector<std::vector<int>> loops;
    {
      std::unordered_map<int, char> seen;
      for (const auto& [ph, start] : rim) {
        if (seen.count(start)) continue;
        std::vector<int> loop;
        auto h = TriMesh::HalfedgeHandle(start);
        do {
          seen.emplace(h.idx(), 1);
          loop.push_back(local[tri.to_vertex_handle(h).idx()]);  // from() of the boundary halfedge
          h = next_rim(h);
        } while (h.is_valid() && h.idx() != start && !seen.count(h.idx()));
        loops.push_back(std::move(loop));
      }
    }
    if (loops.empty()) {
      throw InputError(target.origin + ": the target region covers a whole closed component (" +
                       std::to_string(faces.size()) + " faces); it has no rim to attach");
    }
    if (loops.size() > 1) {
      // A region touching an open border of the target: keep the longest loop as the rim only if
      // the others are the target's own borders, which cannot be sewn; refuse instead.
      throw InputError(target.origin + ": a component of the target region has " + std::to_string(loops.size()) +
                       " boundary loops (it touches an open border or is not a disk)");
    }
    p.loop = std::move(loops[0]);
    // Rings: BFS over the patch's edges. Each face lists the edge from each corner to the next:
    // an inner edge is listed both ways (the two faces run along it opposite ways), a boundary
    // edge one way only, which the BFS does not need (both its ends are on the loop, ring 0).
    p.ring.assign(p.source.size(), -1);
    {
      std::vector<int> first(p.source.size() + 1, 0), adj;
      for (const Tri& t : p.tris) {
        for (int v : t) ++first[v + 1];
      }
      for (std::size_t v = 0; v < p.source.size(); ++v) first[v + 1] += first[v];
      adj.resize(first.back());
      std::vector<int> fill(first.begin(), first.end() - 1);
      for (const Tri& t : p.tris) {
        for (int k = 0; k < 3; ++k) adj[fill[t[k]]++] = t[(k + 1) % 3];
      }
      std::vector<int> queue;
      for (int v : p.loop) {
        p.ring[v] = 0;
        queue.push_back(v);
      }
      for (std::size_t head = 0; head < queue.size(); ++head) {
        const int v = queue[head];
        for (int k = first[v]; k < first[v + 1]; ++k) {
          const int w = adj[k];
          if (p.ring[w] >= 0) continue;
          p.ring[w] = p.ring[v] + 1;
          queue.push_back(w);
        }
      }
    }
    if (p.area > 0) p.centroid /= p.area;
    patches.push_back(std::move(p));
  }
  if (patches.empty()) {
    throw InputError(target.origin + ": the target region holds no usable piece (at least " + std::to_string(min_faces) +
                     " faces forming a disk)");
  }
  return patches;
}

Mesh patch_mesh(const Patch& patch) { return detail::sub_mesh(*patch.target, patch.faces, nullptr); }

namespace {

// Area-weighted mean descriptor row over vertices (each column over its finite entries; NaN
// where none is finite).
Eigen::VectorXd mean_row(const Eigen::MatrixXd& d, const std::vector<std::pair<int, double>>& weighted) {
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(d.cols()), total = Eigen::VectorXd::Zero(d.cols());
  for (const auto& [v, w] : weighted) {
    for (Eigen::Index c = 0; c < d.cols(); ++c) {
      if (std::isfinite(d(v, c))) {
        sum[c] += w * d(v, c);
        total[c] += w;
      }
    }
  }
  for (Eigen::Index c = 0; c < d.cols(); ++c) sum[c] = total[c] > 0 ? sum[c] / total[c] : std::nan("");
  return sum;
}

double finite_distance(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  double s = 0.0;
  for (Eigen::Index c = 0; c < a.size() && c < b.size(); ++c) {
    if (std::isfinite(a[c]) && std::isfinite(b[c])) s += (a[c] - b[c]) * (a[c] - b[c]);
  }
  return std::sqrt(s);
}

}  // namespace

std::vector<int> pair_patches(const Cut& cut, const std::vector<Patch>& patches, const Features& input,
                              const Features& target) {
  const int nh = static_cast<int>(cut.holes.size()), np = static_cast<int>(patches.size());
  if (np < nh) {
    throw InputError("the target region has " + std::to_string(np) + " usable piece(s) for " + std::to_string(nh) +
                     " hole(s) in the selection; each hole needs a piece of its own (paint fewer pieces, or give a "
                     "region with one piece per painted piece)");
  }
  // Position: centroids after the global coarse translate + scale (area ratio).
  double area_s = 0, area_r = 0;
  Vec3 cs = Vec3::Zero(), cr = Vec3::Zero();
  for (const auto& h : cut.holes) {
    area_s += h.area;
    cs += h.area * h.centroid;
  }
  for (const auto& p : patches) {
    area_r += p.area;
    cr += p.area * p.centroid;
  }
  cs /= std::max(area_s, 1e-300);
  cr /= std::max(area_r, 1e-300);
  const double scale = std::sqrt(area_s / std::max(area_r, 1e-300));
  // Meaning: the mean descriptor of each removed part and each patch.
  const TriMesh& it = cut.input->tri();
  std::vector<Eigen::VectorXd> hole_mean, patch_mean;
  for (const auto& h : cut.holes) {
    std::vector<std::pair<int, double>> weighted;
    for (int f : h.faces) {
      const double a = it.calc_face_area(TriMesh::FaceHandle(f)) / 3.0;
      for (auto vh : it.fv_range(TriMesh::FaceHandle(f))) weighted.push_back({vh.idx(), a});
    }
    hole_mean.push_back(mean_row(*input.descriptor, weighted));
  }
  for (const auto& p : patches) {
    const TriMesh& pt = p.target->tri();
    std::vector<std::pair<int, double>> weighted;
    for (int f : p.faces) {
      const double a = pt.calc_face_area(TriMesh::FaceHandle(f)) / 3.0;
      for (auto vh : pt.fv_range(TriMesh::FaceHandle(f))) weighted.push_back({vh.idx(), a});
    }
    patch_mean.push_back(mean_row(*target.descriptor, weighted));
  }
  Eigen::MatrixXd meaning(nh, np), place(nh, np);
  for (int h = 0; h < nh; ++h) {
    for (int p = 0; p < np; ++p) {
      meaning(h, p) = finite_distance(hole_mean[h], patch_mean[p]);
      place(h, p) = (cs + scale * (patches[p].centroid - cr) - cut.holes[h].centroid).norm();
    }
  }
  // Both terms in units of their own mean, so that neither's scale decides: meaning tells a front
  // leg from a hind one, place the left from the right (their descriptors mirror each other).
  const double mm = std::max(meaning.mean(), 1e-300), pm = std::max(place.mean(), 1e-300);
  const Eigen::MatrixXd cost = meaning / mm + place / pm;
  std::vector<int> of_hole(nh, -1);
  if (nh <= 8 && np <= 8) {
    // Exact: every injective hole -> patch map (at most 8!/0! = 40,320).
    std::vector<int> perm(np);
    std::iota(perm.begin(), perm.end(), 0);
    double best = std::numeric_limits<double>::infinity();
    do {
      double c = 0.0;
      for (int h = 0; h < nh; ++h) c += cost(h, perm[h]);
      if (c < best - 1e-12) {
        best = c;
        of_hole.assign(perm.begin(), perm.begin() + nh);
      }
    } while (std::next_permutation(perm.begin(), perm.end()));
  } else {
    // Greedy by increasing cost, one patch per hole.
    std::vector<std::pair<double, std::pair<int, int>>> pairs;
    for (int h = 0; h < nh; ++h) {
      for (int p = 0; p < np; ++p) pairs.push_back({cost(h, p), {h, p}});
    }
    std::sort(pairs.begin(), pairs.end());
    std::vector<char> used(np, 0);
    for (const auto& [c, hp] : pairs) {
      if (of_hole[hp.first] < 0 && !used[hp.second]) {
        of_hole[hp.first] = hp.second;
        used[hp.second] = 1;
      }
    }
  }
  return of_hole;
}

namespace {

// The removed part must stand this far (in loop radii) off the loop's plane for its side to count.
constexpr double kSideMargin = 0.25;

struct IcpRun {
  Similarity transform;
  int iterations = 0;
  double residual = std::numeric_limits<double>::infinity();
  double rms = 0.0;
};

// The terms of Eq. 8 that do not move with the transform (curvature, descriptor), for every
// (hole-boundary vertex, ring vertex) pair: computed once, shared by every ICP iteration and start.
// Descriptor rows copied out contiguously (the descriptor matrix is column-major: a row is
// strided), for the many row distances of the ring choice and the ICP's fixed costs.
struct Rows {
  Rows(const Eigen::MatrixXd& m, const std::vector<int>& rows) : dims(static_cast<int>(m.cols())), data(rows.size() * m.cols()) {
    for (std::size_t r = 0; r < rows.size(); ++r) {
      for (int c = 0; c < dims; ++c) data[r * dims + c] = m(rows[r], c);
    }
  }
  const double* row(std::size_t r) const { return data.data() + r * dims; }
  std::size_t size() const { return dims > 0 ? data.size() / dims : 0; }
  int dims;
  std::vector<double> data;
};

// The squared descriptor distances of descriptor_distance between every row of `a` and every
// row of `b` (the same sums, in the same order), one row of `a` at a time: emit(i, sums to b).
// The columns never finite on one side are dropped up front, those finite on every row of both
// sides need no test.
template <class Emit>
void square_sums(const Rows& a, const Rows& b, Emit emit) {
  const int dims = a.dims;
  const std::size_t na = a.size(), nb = b.size();
  auto column_state = [&](const Rows& r, int c, bool& any, bool& all) {
    any = false;
    all = true;
    for (std::size_t i = 0; i < r.size(); ++i) {
      const bool f = std::isfinite(r.row(i)[c]);
      any = any || f;
      all = all && f;
    }
  };
  std::vector<int> cols;
  std::vector<char> check;
  for (int c = 0; c < dims; ++c) {
    bool any_a, all_a, any_b, all_b;
    column_state(a, c, any_a, all_a);
    column_state(b, c, any_b, all_b);
    if (!any_a || !any_b) continue;
    cols.push_back(c);
    check.push_back(!(all_a && all_b));
  }
  const int k = static_cast<int>(cols.size());
  // `b` is stored dimension-major: the inner loop runs over b's rows, each row's sum taking its
  // terms in dimension order (the same sums as row by row, several rows at once).
  std::vector<double> pa(na * k), pb(nb * k);
  const bool any_check = std::find(check.begin(), check.end(), 1) != check.end();
  std::vector<char> fb(any_check ? nb * k : 0);  // finite entries of `b`, where a column needs the test
  for (std::size_t i = 0; i < na; ++i) {
    for (int j = 0; j < k; ++j) pa[i * k + j] = a.row(i)[cols[j]];
  }
  for (std::size_t i = 0; i < nb; ++i) {
    for (int j = 0; j < k; ++j) {
      pb[j * nb + i] = b.row(i)[cols[j]];
      if (!fb.empty()) fb[j * nb + i] = std::isfinite(pb[j * nb + i]);
    }
  }
  std::vector<double> sum(nb);
  for (std::size_t i = 0; i < na; ++i) {
    const double* x = pa.data() + i * k;
    if (!any_check) {
      // Four of b's rows at a time, their sums kept in registers (two lanes each).
      typedef double Pair2 __attribute__((vector_size(16)));
      std::size_t l = 0;
      for (; l + 4 <= nb; l += 4) {
        Pair2 s01 = {0.0, 0.0}, s23 = {0.0, 0.0};
        for (int j = 0; j < k; ++j) {
          const Pair2 xj = {x[j], x[j]};
          Pair2 y01, y23;
          std::memcpy(&y01, pb.data() + j * nb + l, sizeof y01);
          std::memcpy(&y23, pb.data() + j * nb + l + 2, sizeof y23);
          const Pair2 t01 = xj - y01, t23 = xj - y23;
          s01 += t01 * t01;
          s23 += t23 * t23;
        }
        sum[l] = s01[0];
        sum[l + 1] = s01[1];
        sum[l + 2] = s23[0];
        sum[l + 3] = s23[1];
      }
      for (; l < nb; ++l) {
        double s0 = 0.0;
        for (int j = 0; j < k; ++j) {
          const double t0 = x[j] - pb[j * nb + l];
          s0 += t0 * t0;
        }
        sum[l] = s0;
      }
      emit(i, sum);
      continue;
    }
    std::fill(sum.begin(), sum.end(), 0.0);
    for (int j = 0; j < k; ++j) {
      const double xj = x[j];
      const double* y = pb.data() + j * nb;
      if (!check[j]) {
        for (std::size_t l = 0; l < nb; ++l) sum[l] += (xj - y[l]) * (xj - y[l]);
      } else if (std::isfinite(xj)) {
        const char* fy = fb.data() + j * nb;
        for (std::size_t l = 0; l < nb; ++l) {
          if (fy[l]) sum[l] += (xj - y[l]) * (xj - y[l]);
        }
      }
    }
    emit(i, sum);
  }
}

// descriptor_distance between every row of `a` and every row of `b` (the same sums, in the same
// order): the columns never finite on one side are dropped up front, those finite on every row
// of both sides need no test.
Eigen::MatrixXd row_distances(const Rows& a, const Rows& b) {
  Eigen::MatrixXd d(static_cast<Eigen::Index>(a.size()), static_cast<Eigen::Index>(b.size()));
  square_sums(a, b, [&](std::size_t i, const std::vector<double>& sum) {
    for (std::size_t q = 0; q < sum.size(); ++q) {
      d(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(q)) = std::sqrt(sum[q]);
    }
  });
  return d;
}

// Per row of `a`, the least of its row_distances to `b` (the root of the least sum: the root is
// monotone and correctly rounded, so this is the least root).
std::vector<double> nearest_distances(const Rows& a, const Rows& b) {
  std::vector<double> out(a.size());
  square_sums(a, b, [&](std::size_t i, const std::vector<double>& sum) {
    double m = std::numeric_limits<double>::infinity();
    for (double x : sum) m = std::min(m, x);
    out[i] = std::sqrt(m);
  });
  return out;
}

// The terms of Eq. 8 that do not move with the transform (curvature, descriptor), for every
// (hole-boundary vertex, ring vertex) pair: computed once, shared by every ICP iteration and
// start. `distance` holds the descriptor distances of those pairs.
Eigen::MatrixXd static_costs(const MatchWeights& w, double radius, const Features& input, const std::vector<int>& loop_in,
                             const Features& target, const std::vector<int>& ring_tg, const Eigen::MatrixXd& distance) {
  Eigen::MatrixXd c = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(loop_in.size()), static_cast<Eigen::Index>(ring_tg.size()));
  if (w.curvature == 0 && w.semantic == 0) return c;
  for (std::size_t i = 0; i < loop_in.size(); ++i) {
    for (std::size_t k = 0; k < ring_tg.size(); ++k) {
      const auto ii = static_cast<Eigen::Index>(i), kk = static_cast<Eigen::Index>(k);
      double cost = 0.0;  // match_cost with the position and normal weights 0
      if (w.curvature != 0) {
        cost += w.curvature * std::abs(input.curvature[loop_in[i]] - target.curvature[ring_tg[k]]) * radius * radius;
      }
      if (w.semantic != 0) cost += w.semantic * distance(ii, kk);
      c(ii, kk) = cost;
    }
  }
  return c;
}

// ICP from `start`: each hole-boundary vertex takes the ring vertex of least wd (Eq. 7), then
// Umeyama fits the transform to those pairs; stops when the pairs repeat (or alternate).
IcpRun run_icp(const Features& input, const std::vector<int>& loop_in, const Features& target,
               const std::vector<int>& ring_tg, double radius, double coarse_scale, const Similarity& start,
               const AlignOptions& o, const Eigen::MatrixXd& fixed) {
  IcpRun run;
  run.transform = start;
  std::vector<int> match(loop_in.size(), -1), previous, before_previous;
  const int n = static_cast<int>(loop_in.size());
  Eigen::Matrix3Xd src(3, n), dst(3, n);
  std::vector<Vec3> moved(ring_tg.size()), turned(ring_tg.size());
  // The fixed costs row by row (a loop vertex's costs to every ring vertex, contiguous).
  std::vector<double> fixed_t(loop_in.size() * ring_tg.size());
  for (std::size_t i = 0; i < loop_in.size(); ++i) {
    for (std::size_t k = 0; k < ring_tg.size(); ++k) {
      fixed_t[i * ring_tg.size() + k] = fixed(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k));
    }
  }
  const double wp = o.weights.position / radius, wn = o.weights.normal / M_PI;
  for (int it = 0; it < std::max(1, o.max_iterations); ++it) {
    for (std::size_t k = 0; k < ring_tg.size(); ++k) {
      moved[k] = run.transform.apply(target.position[ring_tg[k]]);
      turned[k] = run.transform.rotation * target.normal[ring_tg[k]];
    }
    double total = 0.0, sq = 0.0;
    for (int i = 0; i < n; ++i) {
      const int v = loop_in[i];
      const Vec3& p = input.position[v];
      const Vec3& nv = input.normal[v];
      double best = std::numeric_limits<double>::infinity();
      const int before = match[i];
      if (wn >= 0) {
        // The least wd, first ring vertex on a tie (as a scan in ring order finds it). The terms
        // before the normal's bound the cost from below (the normal term only adds): a vertex
        // whose bound cannot reach the best so far is not priced. The best starts from the
        // previous iteration's match (usually still the best), else from the least bound.
        const int ring_n = static_cast<int>(ring_tg.size());
        const double* fx = fixed_t.data() + static_cast<std::size_t>(i) * ring_n;
        auto lower = [&](int k) {
          double c = fx[k];
          if (wp != 0) c += wp * (p - moved[k]).norm();
          return c;
        };
        auto full = [&](int k, double c) {
          if (wn != 0) c += wn * std::acos(std::clamp(nv.dot(turned[k]), -1.0, 1.0));
          return c;
        };
        int arg = match[i];
        if (arg < 0) {
          double low = std::numeric_limits<double>::infinity();
          for (int k = 0; k < ring_n; ++k) {
            const double c = lower(k);
            if (c < low) {
              low = c;
              arg = k;
            }
          }
        }
        if (arg >= 0) best = full(arg, lower(arg));
        for (int k = 0; arg >= 0 && k < ring_n; ++k) {
          if (k == arg) continue;
          const double c0 = lower(k);
          if (c0 > best || (c0 == best && k > arg)) continue;
          const double c = full(k, c0);
          if (c < best || (c == best && k < arg)) {
            best = c;
            arg = k;
          }
        }
        if (arg >= 0) match[i] = arg;
      }
      if (wn < 0 || !std::isfinite(best)) {  // the plain scan (no bound; no finite cost kept the old pair)
        match[i] = before;
        best = std::numeric_limits<double>::infinity();
        for (std::size_t k = 0; k < ring_tg.size(); ++k) {
          double c = fixed(i, static_cast<Eigen::Index>(k));
          if (wp != 0) c += wp * (p - moved[k]).norm();
          if (wn != 0) c += wn * std::acos(std::clamp(nv.dot(turned[k]), -1.0, 1.0));
          if (c < best) {
            best = c;
            match[i] = static_cast<int>(k);
          }
        }
      }
      total += best;
      sq += (moved[match[i]] - p).squaredNorm();
    }
    run.residual = total / n;
    run.rms = std::sqrt(sq / n);
    run.iterations = it;
    if (match == previous || match == before_previous) break;
    before_previous = std::move(previous);
    previous = match;
    for (int i = 0; i < n; ++i) {
      src.col(i) = coarse_scale * target.position[ring_tg[match[i]]];
      dst.col(i) = input.position[loop_in[i]];
    }
    Similarity t = from_matrix(Eigen::umeyama(src, dst, o.scale));
    t.scale *= coarse_scale;
    run.transform = t;
    run.iterations = it + 1;
  }
  return run;
}

}  // namespace

Alignment align_patch(const Features& input, const Cut& cut, int hole, const Features& target, const Patch& patch,
                      const AlignOptions& o) {
  const Hole& h = cut.holes.at(hole);
  std::vector<int> loop_in;
  std::vector<Vec3> loop_pts;
  for (int v : h.loop) {
    loop_in.push_back(cut.source[v]);
    loop_pts.push_back(input.position[cut.source[v]]);
  }
  const Vec3 loop_center = mean_of(loop_pts);
  double radius = 0.0;
  for (const auto& p : loop_pts) radius += (p - loop_center).norm();
  radius = std::max(radius / static_cast<double>(loop_pts.size()), 1e-12);

  Alignment out;
  // Eq. 5-6: the ring whose descriptors are closest to the hole boundary's.
  const int depth = *std::max_element(patch.ring.begin(), patch.ring.end());
  const int last = std::max(0, static_cast<int>(std::floor(o.max_ring_depth * depth)));
  std::vector<std::vector<int>> rings(depth + 1);
  for (int v = 0; v < patch.num_vertices(); ++v) {
    if (patch.ring[v] >= 0) rings[patch.ring[v]].push_back(patch.source[v]);
  }
  if (o.ring >= 0) {
    out.ring = std::min(o.ring, last);
  } else if (o.weights.semantic > 0) {
    double best = std::numeric_limits<double>::infinity();
    const Rows loop_rows(*input.descriptor, loop_in);
    for (int i = 0; i <= last; ++i) {
      if (rings[i].size() < 3) break;
      // Per loop vertex, the least distance to the ring.
      double cost = 0.0;
      for (double m : nearest_distances(loop_rows, Rows(*target.descriptor, rings[i]))) cost += m;
      out.ring_cost.push_back(cost);
      if (cost < best) {
        best = cost;
        out.ring = i;
      }
    }
  }
  const std::vector<int>& ring = rings[out.ring];

  // Coarse: scale by the areas the selection and the patch inside the chosen ring cover,
  // translate the ring's centroid onto the hole boundary's.
  double inner_area = 0.0;
  Vec3 inner_centroid = Vec3::Zero();  // area-weighted, target coordinates
  const TriMesh& pt = patch.target->tri();
  for (std::size_t k = 0; k < patch.tris.size(); ++k) {
    const Tri& t = patch.tris[k];
    if (patch.ring[t[0]] >= out.ring && patch.ring[t[1]] >= out.ring && patch.ring[t[2]] >= out.ring) {
      const double a = pt.calc_face_area(TriMesh::FaceHandle(patch.faces[k]));
      inner_area += a;
      inner_centroid += a * (target.position[patch.source[t[0]]] + target.position[patch.source[t[1]]] +
                             target.position[patch.source[t[2]]]) / 3.0;
    }
  }
  if (inner_area > 0) inner_centroid /= inner_area;
  const double coarse_scale = std::sqrt(h.area / std::max(inner_area, 1e-300));
  std::vector<Vec3> ring_pts;
  for (int x : ring) ring_pts.push_back(target.position[x]);
  Similarity coarse;
  coarse.scale = coarse_scale;
  coarse.translation = loop_center - coarse_scale * mean_of(ring_pts);

  Eigen::MatrixXd distance;
  if (o.weights.semantic != 0) {
    distance = row_distances(Rows(*input.descriptor, loop_in), Rows(*target.descriptor, ring));
  } else {
    distance = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(loop_in.size()), static_cast<Eigen::Index>(ring.size()));
  }
  const Eigen::MatrixXd fixed = static_costs(o.weights, radius, input, loop_in, target, ring, distance);
  // The hole's side: the loop's normal (vector area), signed towards the removed part's centroid.
  Vec3 hole_normal = Vec3::Zero();
  for (std::size_t k = 0; k < loop_pts.size(); ++k) {
    hole_normal += (loop_pts[k] - loop_center).cross(loop_pts[(k + 1) % loop_pts.size()] - loop_center);
  }
  if (hole_normal.norm() > 0) hole_normal.normalize();
  double hole_side = (h.centroid - loop_center).dot(hole_normal) / radius;
  if (hole_side < 0) {
    hole_normal = -hole_normal;
    hole_side = -hole_side;
  }
  auto side = [&](const Similarity& t) { return (t.apply(inner_centroid) - loop_center).dot(hole_normal) / radius; };

  // A part that stands off its rim (a head, a leg) has a direction to keep; a shallow patch (a
  // disk painted on a cheek) has none, and its seam is all there is to fit.
  if (o.whole_region && hole_side >= o.min_region_depth) {
    const RegionFit region = fit_region(input, cut, hole, target, patch, out.ring, coarse_scale);
    if (region.ok) {
      out.from_region = true;
      // The part's direction under a transform: rim centre to the new part's centroid.
      auto direction = [&](const Similarity& t) {
        const Vec3 d = t.apply(inner_centroid) - loop_center;
        return d.norm() > 0 ? Vec3(d.normalized()) : d;
      };
      const Vec3 goal = direction(region.transform);
      auto turn = [&](const Similarity& t) {
        return std::acos(std::clamp(direction(t).dot(goal), -1.0, 1.0)) * 180.0 / M_PI;
      };
      // The rim ICP refines the seam from the region's fit, and is kept only within a bounded
      // rotation of it: every rotation the rim leaves free (a round rim's twist and tilts) stays
      // the region's.
      bool found = false;
      IcpRun best = run_icp(input, loop_in, target, ring, radius, coarse_scale, region.transform, o, fixed);
      const double rotated =
          Eigen::AngleAxisd(best.transform.rotation * region.transform.rotation.transpose()).angle() * 180.0 / M_PI;
      if (rotated <= o.max_turn_deg) {
        out.turn_deg = turn(best.transform);
        found = true;
      }
      if (!found) {
        // The rim fit turns the part further than allowed: its rotation clamped to the bound (the
        // same axis, `max_turn_deg` of angle from the region's), its scale kept, and the ring's
        // centre put where the rim fit put it. The seam's soft ICP closes the rest.
        const Eigen::AngleAxisd delta(best.transform.rotation * region.transform.rotation.transpose());
        const Vec3 ring_center = mean_of(ring_pts);
        const Vec3 landed = best.transform.apply(ring_center);
        Similarity clamped = best.transform;
        clamped.rotation =
            Eigen::AngleAxisd(o.max_turn_deg * M_PI / 180.0, delta.axis()).toRotationMatrix() * region.transform.rotation;
        clamped.translation = landed - clamped.scale * (clamped.rotation * ring_center);
        best.transform = clamped;
        best.rms = region.rms;
        out.turn_deg = turn(best.transform);
        out.rim_refined = false;
      }
      out.side = side(best.transform);
      out.transform = best.transform;
      out.iterations = best.iterations;
      out.residual = best.residual;
      out.rms = best.rms;
      return out;
    }
  }

  IcpRun best = run_icp(input, loop_in, target, ring, radius, coarse_scale, coarse, o, fixed);
  std::vector<Similarity> starts{coarse};
  if (o.weights.semantic > 0) {
    // A second start whose first pairs come from the descriptors alone: it finds the rotation
    // when the coarse start is far off (a target in another pose or orientation).
    AlignOptions semantic_only = o;
    semantic_only.weights = {0.0, 0.0, 0.0, 1.0};
    semantic_only.max_iterations = 1;
    const IcpRun seed = run_icp(input, loop_in, target, ring, radius, coarse_scale, coarse, semantic_only,
                                static_costs(semantic_only.weights, radius, input, loop_in, target, ring, distance));
    const IcpRun other = run_icp(input, loop_in, target, ring, radius, coarse_scale, seed.transform, o, fixed);
    if (other.residual < best.residual) best = other;
    starts.push_back(seed.transform);
  }
  // The new part replaces the removed one, so it lies on the removed part's side of the hole
  // loop. Rim-to-ring matching cannot tell the sides apart (a tube's loop and a ring fit each
  // other as well turned over, normals included): a patch turned over lies inside the kept
  // part. Then each start is tried again turned half round an axis in the loop's plane, and the
  // best run on the removed part's side is kept (none: the best run, as before).
  out.side = side(best.transform);
  if (hole_side > kSideMargin && out.side < 0) {
    // Half turn about the axis from the loop's centre towards its first vertex (in the plane).
    Vec3 axis = loop_pts[0] - loop_center;
    axis -= axis.dot(hole_normal) * hole_normal;
    if (axis.norm() > 0) {
      axis.normalize();
      const Eigen::Matrix3d half = Eigen::AngleAxisd(M_PI, axis).toRotationMatrix();
      bool found = false;
      IcpRun turned_best;
      for (const Similarity& s0 : starts) {
        Similarity t = s0;
        t.rotation = half * s0.rotation;
        t.translation = half * (s0.translation - loop_center) + loop_center;
        const IcpRun run = run_icp(input, loop_in, target, ring, radius, coarse_scale, t, o, fixed);
        if (side(run.transform) > 0 && (!found || run.residual < turned_best.residual)) {
          turned_best = run;
          found = true;
        }
      }
      if (found) {
        best = turned_best;
        out.side = side(best.transform);
        out.turned = true;
      }
    }
  }
  out.transform = best.transform;
  out.iterations = best.iterations;
  out.residual = best.residual;
  out.rms = best.rms;
  return out;
}

}  // namespace graft::transfer
