// Face sets on a mesh: components, cleaning a set's border, sub-meshes, edge distances.
#include "core/transfer/align.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <numeric>
#include <queue>
#include <string>

#include "core/mesh/topology.hpp"
#include "core/transfer/detail.hpp"
#include "core/util/error.hpp"

namespace graft::transfer {

namespace detail {

namespace {
int find_root(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}
}  // namespace

std::vector<std::vector<int>> face_components(const Mesh& mesh, const std::vector<int>& faces,
                                              std::vector<int>* component) {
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
// The floods and their per-component choice share the flood numbering, which must match a scan
// over the whole list (see above).
// NOLINTNEXTLINE(readability-function-size): see above.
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
  // The floods still roots, ascending: a merged flood never is one again, and the rounds below
  // walk only these (in the order a walk over every flood would take them).
  std::vector<int> live(floods.size());
  std::iota(live.begin(), live.end(), 0);
  for (int round = 0;; ++round) {
    // Stop when each component has at most one growing piece, larger than its finished ones.
    tally.clear();
    live.erase(std::remove_if(live.begin(), live.end(), [&](int k) { return flood_root(k) != k; }), live.end());
    for (int k : live) {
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
    for (int k : live) {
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

// The cleaning loop and its incremental state (the border, the places in `members`, the pieces),
// marked below, which separate functions would all have to pass along.
// NOLINTNEXTLINE(readability-function-size): see above.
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

}  // namespace detail

}  // namespace graft::transfer
