#include "core/transfer/fuse.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <functional>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <queue>
#include <cstdint>
#include <string>
#include <unordered_map>

#include "core/mesh/adjacency.hpp"
#include "core/mesh/topology.hpp"
#include "core/transfer/detail.hpp"
#include "core/transfer/seam_cgal.hpp"
#include "core/util/error.hpp"
#include "core/util/timing.hpp"

namespace graft::transfer {

namespace {

constexpr int kRepairRings = 6;  // rings of faces around the crossing faces that CGAL's repair checks
// This many crossing pairs or fewer are repaired before the band is widened; it is widened only
// when that repair does not leave the surface clean (a wider band can fold anew).
constexpr int kRepairBeforeWidening = 8;

// A face by its corners' positions, from the corner whose position is least (coordinates in
// order), so that a face keeps its key when the vertices and faces are renumbered.
using FaceCorners = std::array<double, 9>;
FaceCorners corners_of(const Surface& s, std::size_t f) {
  const Tri& t = s.faces[f];
  auto less = [&](int a, int b) {
    const Vec3 &p = s.vertices[a], &q = s.vertices[b];
    return std::lexicographical_compare(p.data(), p.data() + 3, q.data(), q.data() + 3);
  };
  int first = 0;
  for (int k = 1; k < 3; ++k) {
    if (less(t[k], t[first])) first = k;
  }
  FaceCorners c{};
  for (int k = 0; k < 3; ++k) {
    const Vec3& p = s.vertices[t[(first + k) % 3]];
    for (int d = 0; d < 3; ++d) c[3 * k + d] = p[d];
  }
  return c;
}
struct FaceCornersHash {
  std::size_t operator()(const FaceCorners& c) const {
    std::size_t h = 0;
    for (double x : c) h = h * 1000003u ^ std::hash<double>()(x);
    return h;
  }
};

double smooth(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3.0 - 2.0 * x);
}

double point_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

// Largest distance from a vertex of one loop to the polyline of the other, both ways.
double loop_gap(const std::vector<Vec3>& a, const std::vector<Vec3>& b) {
  auto one_way = [](const std::vector<Vec3>& from, const std::vector<Vec3>& to) {
    double worst = 0.0;
    for (const Vec3& p : from) {
      double best = std::numeric_limits<double>::infinity();
      for (std::size_t k = 0; k < to.size(); ++k)
        best = std::min(best, point_segment(p, to[k], to[(k + 1) % to.size()]));
      worst = std::max(worst, best);
    }
    return worst;
  };
  return std::max(one_way(a, b), one_way(b, a));
}

// A point pair of the soft ICP: `src` on the moving part, `dst` its match on the other part,
// `anchor` the seam vertex (index along the moving part's loop) whose transform it informs.
struct Pair {
  Vec3 src, dst;
  int anchor;
};

// One rigid transform per seam vertex, fitted (Umeyama, no scale) to the pairs anchored within
// `window` seam vertices of it. Windows overlap, so neighbouring transforms vary smoothly: the
// local rigid pieces of SnapPaste's deformation, indexed by the seam.
std::vector<Similarity> local_transforms(const std::vector<Pair>& pairs, int loop_size, int window) {
  std::vector<std::vector<int>> by_anchor(loop_size);
  for (int k = 0; k < static_cast<int>(pairs.size()); ++k) by_anchor[pairs[k].anchor].push_back(k);
  std::vector<Similarity> out(loop_size);
  std::vector<int> chosen;
  for (int j = 0; j < loop_size; ++j) {
    chosen.clear();
    for (int o = -window; o <= window; ++o) {
      const int a = ((j + o) % loop_size + loop_size) % loop_size;
      chosen.insert(chosen.end(), by_anchor[a].begin(), by_anchor[a].end());
      if (2 * window + 1 >= loop_size && o >= loop_size - window - 1) break;
    }
    if (chosen.empty()) continue;
    const int n = static_cast<int>(chosen.size());
    Eigen::Matrix3Xd s(3, n), d(3, n);
    for (int i = 0; i < n; ++i) {
      s.col(i) = pairs[chosen[i]].src;
      d.col(i) = pairs[chosen[i]].dst;
    }
    if (n >= 4) {
      const Eigen::Matrix4d m = Eigen::umeyama(s, d, false);
      out[j].rotation = m.topLeftCorner<3, 3>();
      out[j].translation = m.topRightCorner<3, 1>();
    } else {
      out[j].translation = (d.rowwise().mean() - s.rowwise().mean());
    }
  }
  return out;
}

// The side of one seam: a part's vertices, its loop, distances from it, and what Eq. 8 needs.
struct Side {
  std::vector<Vec3>* pos = nullptr;  // positions being moved (shared with the output)
  std::vector<Vec3> normal;          // per vertex, in input coordinates
  std::vector<int> feature;          // per vertex, index into the Features of its mesh
  const Features* features = nullptr;
  std::vector<int> loop;     // seam loop (vertex indices of this side)
  std::vector<double> dist;  // edge distance from the loop, input units
  std::vector<int> nearest;  // nearest loop position
  std::vector<int> band;     // vertices that take part in the snapping
  std::vector<int> overlap;  // vertices past the seam that overlay the other part
  std::vector<char> is_overlap;
};

int best_match(const MatchWeights& w, double radius, const Side& from, int u, const Side& to,
               const std::vector<int>& candidates) {
  double best = std::numeric_limits<double>::infinity();
  int arg = -1;
  for (int x : candidates) {
    const double c = match_cost(w, radius, *from.features, from.feature[u], (*from.pos)[u], from.normal[u],
                                *to.features, to.feature[x], (*to.pos)[x], to.normal[x]);
    if (c < best) {
      best = c;
      arg = x;
    }
  }
  return arg;
}

// Uniform grid over a point subset, cell = the query radius: the candidates of a radius query
// are the points of the 27 cells around it (the overlap pairs are dropped beyond that radius
// anyway, so only those compete under Eq. 8).
class PointGrid {
 public:
  PointGrid(const std::vector<Vec3>& pos, const std::vector<int>& ids, double cell) : pos_(pos), cell_(cell) {
    cells_.reserve(ids.size());
    for (int id : ids) cells_[key(cell_of(pos[id]))].push_back(id);
  }
  // Ids within `r` (<= cell) of p, into `out` (cleared).
  void query(const Vec3& p, double r, std::vector<int>& out) const {
    out.clear();
    const Eigen::Vector3i c = cell_of(p);
    const double r2 = r * r;
    for (int dx = -1; dx <= 1; ++dx) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = cells_.find(key(c + Eigen::Vector3i(dx, dy, dz)));
          if (it == cells_.end()) continue;
          for (int id : it->second) {
            if ((pos_[id] - p).squaredNorm() <= r2) out.push_back(id);
          }
        }
      }
    }
  }

 private:
  Eigen::Vector3i cell_of(const Vec3& p) const {
    return {static_cast<int>(std::floor(p.x() / cell_)), static_cast<int>(std::floor(p.y() / cell_)),
            static_cast<int>(std::floor(p.z() / cell_))};
  }
  static std::int64_t key(const Eigen::Vector3i& c) {
    return (static_cast<std::int64_t>(c.x() & 0x1fffff) << 42) | (static_cast<std::int64_t>(c.y() & 0x1fffff) << 21) |
           static_cast<std::int64_t>(c.z() & 0x1fffff);
  }
  const std::vector<Vec3>& pos_;
  double cell_;
  std::unordered_map<std::int64_t, std::vector<int>> cells_;
};

// One soft-ICP step moving `mover` toward `other`.
void snap_step(Side& mover, const Side& other, const MatchWeights& w, double radius, double support, double alpha,
               int window, double max_pair) {
  std::vector<Pair> pairs;
  for (int i = 0; i < static_cast<int>(mover.loop.size()); ++i) {
    const int u = mover.loop[i];
    const int x = best_match(w, radius, mover, u, other, other.loop);
    pairs.push_back({(*mover.pos)[u], (*other.pos)[x], i});
  }
  // The overlap: the mover's vertices that lie over the other part (its band, or its part past
  // the seam) pair with the other side's vertices there.
  const std::vector<int>& mine = mover.overlap.empty() ? mover.band : mover.overlap;
  const std::vector<int>& theirs = other.overlap.empty() ? other.band : other.overlap;
  if ((!mover.overlap.empty() || !other.overlap.empty()) && max_pair > 0) {
    const PointGrid grid(*other.pos, theirs, max_pair);
    std::vector<int> near;
    for (int u : mine) {
      if (mover.dist[u] == 0.0 && !mover.is_overlap[u]) continue;  // seam vertices paired above
      grid.query((*mover.pos)[u], max_pair, near);
      const int x = best_match(w, radius, mover, u, other, near);
      if (x < 0) continue;
      pairs.push_back({(*mover.pos)[u], (*other.pos)[x], mover.nearest[u]});
    }
  }
  const auto transforms = local_transforms(pairs, static_cast<int>(mover.loop.size()), window);
  std::vector<Vec3>& pos = *mover.pos;
  for (int u = 0; u < static_cast<int>(pos.size()); ++u) {
    if (mover.nearest[u] < 0) continue;
    double weight;
    if (mover.is_overlap[u]) {
      weight = 1.0;
    } else if (mover.dist[u] <= support) {
      weight = smooth(1.0 - mover.dist[u] / support);
    } else {
      continue;
    }
    const Similarity& t = transforms[mover.nearest[u]];
    pos[u] += alpha * weight * (t.apply(pos[u]) - pos[u]);
  }
}

// Label patches (faces joined across edges with equal labels) lying wholly in the seam band,
// while their label has a patch reaching outside it (or a larger one), take the label their
// border shares most edges with: the band's labels continue the two sides' instead of speckling.
void merge_stray_labels(const Mesh& mesh, std::vector<int>& label, const std::vector<char>& band) {
  const TriMesh& tri = mesh.tri();
  const int nf = mesh.num_faces();
  for (int round = 0; round < 8; ++round) {
    std::vector<int> parent(nf);
    std::iota(parent.begin(), parent.end(), 0);
    auto root = [&](int x) {
      while (parent[x] != x) x = parent[x] = parent[parent[x]];
      return x;
    };
    for (auto eh : tri.edges()) {
      const auto f0 = tri.face_handle(tri.halfedge_handle(eh, 0));
      const auto f1 = tri.face_handle(tri.halfedge_handle(eh, 1));
      if (!f0.is_valid() || !f1.is_valid() || label[f0.idx()] != label[f1.idx()]) continue;
      parent[root(f0.idx())] = root(f1.idx());
    }
    std::vector<int> size(nf, 0);
    std::vector<char> outside(nf, 0);
    for (int f = 0; f < nf; ++f) {
      const int r = root(f);
      ++size[r];
      outside[r] |= !band[f];
    }
    // Per label: does a patch reach outside the band; the largest patch.
    std::map<int, std::pair<bool, int>> best;  // label -> (has outside patch, largest size)
    for (int f = 0; f < nf; ++f) {
      if (root(f) != f) continue;
      auto& b = best[label[f]];
      b.first = b.first || outside[f];
      b.second = std::max(b.second, size[f]);
    }
    std::vector<char> stray(nf, 0);
    bool any = false;
    for (int f = 0; f < nf; ++f) {
      if (root(f) != f || outside[f]) continue;
      const auto& b = best[label[f]];
      if (b.first || size[f] < b.second) stray[f] = any = 1;
    }
    if (!any) return;
    // Votes across each stray patch's border.
    std::map<int, std::map<int, int>> votes;  // root -> label -> shared edges
    for (auto eh : tri.edges()) {
      const auto f0 = tri.face_handle(tri.halfedge_handle(eh, 0));
      const auto f1 = tri.face_handle(tri.halfedge_handle(eh, 1));
      if (!f0.is_valid() || !f1.is_valid() || label[f0.idx()] == label[f1.idx()]) continue;
      const int r0 = root(f0.idx()), r1 = root(f1.idx());
      if (stray[r0]) ++votes[r0][label[f1.idx()]];
      if (stray[r1]) ++votes[r1][label[f0.idx()]];
    }
    std::map<int, int> to;
    for (const auto& [r, v] : votes) {
      int arg = label[r], most = -1;
      for (const auto& [l, n] : v) {
        if (n > most) {
          most = n;
          arg = l;
        }
      }
      to[r] = arg;
    }
    bool changed = false;
    for (int f = 0; f < nf; ++f) {
      const auto it = to.find(root(f));
      if (it != to.end() && label[f] != it->second) {
        label[f] = it->second;
        changed = true;
      }
    }
    if (!changed) return;
  }
}

// METHOD §5's seam smoothness: dihedral angles (between face normals) across the edges of the
// seam band, beside the rest of the surface's mean for comparison.
void measure_seam(const Mesh& mesh, const std::vector<char>& band, Fused& result) {
  const TriMesh& tri = mesh.tri();
  double seam_sum = 0.0, rest_sum = 0.0, seam_max = 0.0;
  int seam_n = 0, rest_n = 0;
  for (auto eh : tri.edges()) {
    const auto f0 = tri.face_handle(tri.halfedge_handle(eh, 0));
    const auto f1 = tri.face_handle(tri.halfedge_handle(eh, 1));
    if (!f0.is_valid() || !f1.is_valid()) continue;
    const auto n0 = tri.calc_face_normal(f0), n1 = tri.calc_face_normal(f1);
    const double deg = std::acos(std::clamp(OpenMesh::dot(n0, n1), -1.0, 1.0)) * 180.0 / M_PI;
    if (band[f0.idx()] || band[f1.idx()]) {
      seam_sum += deg;
      seam_max = std::max(seam_max, deg);
      ++seam_n;
    } else {
      rest_sum += deg;
      ++rest_n;
    }
  }
  result.seam_max_dihedral_deg = seam_max;
  result.seam_mean_dihedral_deg = seam_n > 0 ? seam_sum / seam_n : 0.0;
  result.mean_dihedral_deg = rest_n > 0 ? rest_sum / rest_n : 0.0;
}

}  // namespace

std::vector<Tri> bridge_loops(const std::vector<int>& a, const std::vector<int>& b,
                              const std::vector<Vec3>& positions) {
  std::vector<Tri> out;
  if (a.size() < 2 || b.size() < 2) return out;
  std::vector<int> r(b.rbegin(), b.rend());  // runs along `a`
  std::size_t start = 0;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t j = 0; j < r.size(); ++j) {
    const double d = (positions[r[j]] - positions[a[0]]).squaredNorm();
    if (d < best) {
      best = d;
      start = j;
    }
  }
  std::rotate(r.begin(), r.begin() + static_cast<long>(start), r.end());
  const std::size_t n = a.size(), m = r.size();
  std::size_t i = 0, j = 0;
  auto A = [&](std::size_t k) { return a[k % n]; };
  auto B = [&](std::size_t k) { return r[k % m]; };
  while (i < n || j < m) {
    bool advance_a;
    // States (n, 0) and (0, m) would reuse the first diagonal (a0, b0) a third time.
    if (i == n || (i + 1 == n && j == 0)) {
      advance_a = false;
    } else if (j == m || (j + 1 == m && i == 0)) {
      advance_a = true;
    } else {
      const double da = (positions[A(i + 1)] - positions[B(j)]).squaredNorm();
      const double db = (positions[A(i)] - positions[B(j + 1)]).squaredNorm();
      advance_a = da <= db;
    }
    if (advance_a) {
      out.push_back({A(i), A(i + 1), B(j)});
      ++i;
    } else {
      out.push_back({A(i), B(j + 1), B(j)});
      ++j;
    }
  }
  return out;
}

// detail::edge_dijkstra on the kept part of a cut, in kept vertex indices, without building it:
// the kept edges of the input, visited in the order the kept mesh's circulators would give
// (around a hole's loop vertex, from its boundary halfedge on).
static void kept_dijkstra(const Cut& cut, const detail::KeptNumbering& kn, const std::vector<int>& sources,
                          std::vector<double>& dist, std::vector<int>& nearest, double limit) {
  const TriMesh& tri = cut.input->tri();
  const int n = static_cast<int>(cut.source.size());
  dist.assign(n, std::numeric_limits<double>::infinity());
  nearest.assign(n, -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
  for (int i = 0; i < static_cast<int>(sources.size()); ++i) {
    dist[sources[i]] = 0.0;
    nearest[sources[i]] = i;
    queue.push({0.0, sources[i]});
  }
  auto removed = [&](TriMesh::FaceHandle f) { return !f.is_valid() || cut.removed[f.idx()]; };
  std::vector<TriMesh::HalfedgeHandle> around;
  while (!queue.empty()) {
    const auto [d, v] = queue.top();
    queue.pop();
    if (d > dist[v] || d > limit) continue;
    const auto vh = TriMesh::VertexHandle(cut.source[v]);
    around.clear();
    std::size_t start = 0;
    for (auto heh : tri.voh_range(vh)) {
      const bool gone = removed(tri.face_handle(heh));
      if (gone && !removed(tri.opposite_face_handle(heh))) start = around.size();  // the kept boundary halfedge
      around.push_back(heh);
    }
    for (std::size_t k = 0; k < around.size(); ++k) {
      const auto heh = around[(start + k) % around.size()];
      if (removed(tri.face_handle(heh)) && removed(tri.opposite_face_handle(heh))) continue;  // not a kept edge
      const int w = kn.vertex[tri.to_vertex_handle(heh).idx()];
      const double nd = d + tri.calc_edge_length(heh);
      if (nd < dist[w]) {
        dist[w] = nd;
        nearest[w] = nearest[v];
        queue.push({nd, w});
      }
    }
  }
}

// The fusion in its order (the kept part, labels, per patch its mesh, soft ICP, seam and bridge; the
// band, its re-meshing and the repair), marked below, over the one index space of the result that
// every step writes into.
// NOLINTNEXTLINE(readability-function-size): see above.
Fused fuse(const Cut& cut, const Features& input, const Features& target, const std::vector<Part>& parts,
           const FuseOptions& o) {
  Fused result;
  auto t_step = std::chrono::steady_clock::now();
  // The kept part is not built as a mesh: its faces, edges and vertices come from the input,
  // numbered as a copy of the input with the removed faces deleted and collected would be.
  const Mesh& source_mesh = *cut.input;
  const TriMesh& st = source_mesh.tri();
  const detail::KeptNumbering kn = detail::kept_numbering(cut);
  const int n_kept = static_cast<int>(cut.source.size());
  std::vector<Vec3> kpos(n_kept);
  for (int v = 0; v < n_kept; ++v) kpos[v] = input.position[cut.source[v]];
  double edge = 0.0;
  for (int e : kn.edges) edge += st.calc_edge_length(TriMesh::EdgeHandle(e));
  if (!kn.edges.empty()) edge /= static_cast<double>(kn.edges.size());

  // Labels of the result: the input's names, then the target's that the input lacks.
  Labels labels;
  labels.names = source_mesh.label_names();
  auto label_index = [&](const std::string& name) {
    for (std::size_t k = 0; k < labels.names.size(); ++k) {
      if (label_key(labels.names[k]) == label_key(name)) return static_cast<int>(k);
    }
    labels.names.push_back(name);
    return static_cast<int>(labels.names.size()) - 1;
  };

  Surface out;
  out.vertices = kpos;  // replaced after the snapping
  for (int f : kn.faces) {
    Tri t{};
    int k = 0;
    for (auto vh : st.fv_range(TriMesh::FaceHandle(f))) t[k++] = kn.vertex[vh.idx()];
    out.faces.push_back(t);
    labels.face.push_back(source_mesh.has_labels() ? source_mesh.face_label(f) : Labels::kNone);
  }
  std::vector<char> bridge_face(out.faces.size(), 0);
  std::vector<int> bridge_seam;  // per face: the seam (part) of a bridge face, -1 otherwise (grown lazily)
  std::vector<std::vector<Vec3>> part_pos(parts.size());
  std::vector<Surface> new_parts;  // each part as cut from the donor, for its own intersections
  // Faces of the new parts numbered across the parts (part pi's faces from part_face_offset[pi]),
  // and per face of the joined surface that id where the face is its part's face carried rigidly
  // (every vertex where the alignment put it, untouched by the soft ICP), -1 elsewhere.
  std::vector<int> part_face_offset{0};
  std::vector<int> joined_rigid;
  std::vector<std::vector<int>> part_offset_vertices(parts.size());

  Side kside;
  kside.pos = &kpos;
  kside.features = &input;
  kside.feature = cut.source;
  for (int v = 0; v < n_kept; ++v) kside.normal.push_back(input.normal[cut.source[v]]);

  for (std::size_t pi = 0; pi < parts.size(); ++pi) {
    const Part& part = parts[pi];
    const Patch& patch = *part.patch;
    const Hole& hole = cut.holes.at(part.hole);
    const Similarity& tr = part.alignment.transform;
    SeamReport report;
    report.hole = part.hole;
    report.ring = part.alignment.ring;
    report.loop_vertices = static_cast<int>(hole.loop.size());

    // The patch as a mesh (alignment works on its arrays; it is built here).
    const Mesh patch_surface = patch_mesh(patch);
    // The patch inside the chosen ring: what fills the hole. The rings outside overlay the input.
    std::vector<char> inner(patch_surface.num_faces(), 0);
    for (auto fh : patch_surface.tri().faces()) {
      bool all = true;
      for (auto vh : patch_surface.tri().fv_range(fh)) all = all && patch.ring[vh.idx()] >= part.alignment.ring;
      inner[fh.idx()] = all;
    }
    detail::clean_face_set(patch_surface, inner, false);
    auto comps = detail::face_components(patch_surface, inner);
    std::vector<int> keep_faces;
    for (const auto& c : comps) {
      if (c.size() > keep_faces.size()) keep_faces = c;
    }
    std::vector<int> pc_source;
    Mesh pc;
    std::vector<std::vector<int>> pc_loops;
    if (!keep_faces.empty()) {
      pc = detail::sub_mesh(patch_surface, keep_faces, &pc_source);
      pc_loops = boundary_loops(pc);
    }
    if (pc_loops.size() != 1) {  // the ring did not give a disk: use the whole patch
      keep_faces.resize(patch_surface.num_faces());
      for (int f = 0; f < patch_surface.num_faces(); ++f) keep_faces[f] = f;
      pc = detail::sub_mesh(patch_surface, keep_faces, &pc_source);
      pc_loops = boundary_loops(pc);
      report.ring = 0;
    }

    new_parts.push_back(pc.to_surface());
    // The patch side, in patch-vertex indices, positions aligned into the input's frame.
    std::vector<Vec3>& ppos = part_pos[pi];
    ppos.resize(patch_surface.num_vertices());
    Side pside;
    pside.pos = &ppos;
    pside.features = &target;
    pside.feature = patch.source;
    for (int u = 0; u < patch_surface.num_vertices(); ++u) {
      ppos[u] = tr.apply(target.position[patch.source[u]]);
      pside.normal.push_back(tr.rotation * target.normal[patch.source[u]]);
    }
    const std::vector<Vec3> rigid_pos = ppos;
    for (int v : pc_loops[0]) pside.loop.push_back(pc_source[v]);
    std::vector<char> in_pc(patch_surface.num_vertices(), 0);
    for (int u : pc_source) in_pc[u] = 1;
    detail::edge_dijkstra(patch_surface, pside.loop, pside.dist, pside.nearest,
                          std::numeric_limits<double>::infinity());
    pside.is_overlap.assign(patch_surface.num_vertices(), 0);
    double overlap_width = 0.0;
    for (int u = 0; u < patch_surface.num_vertices(); ++u) {
      pside.dist[u] *= tr.scale;
      if (!in_pc[u]) {
        pside.is_overlap[u] = 1;
        pside.overlap.push_back(u);
        overlap_width = std::max(overlap_width, pside.dist[u]);
      }
    }
    std::vector<Vec3> hole_pts;
    for (int v : hole.loop) hole_pts.push_back(kpos[v]);
    Vec3 center = Vec3::Zero();
    for (const auto& p : hole_pts) center += p;
    center /= static_cast<double>(hole_pts.size());
    double radius = 0.0;
    for (const auto& p : hole_pts) radius += (p - center).norm();
    radius = std::max(radius / static_cast<double>(hole_pts.size()), 1e-12);
    const double width = o.band > 0 ? o.band : std::clamp(overlap_width, 3.0 * edge, std::max(3.0 * edge, radius));
    report.band_width = width;

    kside.loop = hole.loop;
    kept_dijkstra(cut, kn, kside.loop, kside.dist, kside.nearest, width);
    kside.is_overlap.assign(n_kept, 0);
    kside.band.clear();
    for (int v = 0; v < n_kept; ++v) {
      if (kside.dist[v] <= width) {
        kside.band.push_back(v);
      } else {
        kside.nearest[v] = -1;  // outside this seam's reach
      }
    }
    for (int u = 0; u < patch_surface.num_vertices(); ++u) {
      if (in_pc[u] && pside.dist[u] <= width) pside.band.push_back(u);
    }

    auto loop_points = [](const std::vector<Vec3>& pos, const std::vector<int>& loop) {
      std::vector<Vec3> pts;
      for (int v : loop) pts.push_back(pos[v]);
      return pts;
    };
    report.gap_before = loop_gap(loop_points(kpos, kside.loop), loop_points(ppos, pside.loop));

    // Soft ICP: the parts move alternately, each half-way (all the way on the last step), by
    // local rigid transforms whose weight decays from the seam over a shrinking support.
    MatchWeights w = o.weights;
    for (int it = 0; it < o.iterations; ++it) {
      const double support = std::max(width * std::pow(1.0 - std::clamp(o.elasticity, 0.0, 1.0), it), edge);
      const double alpha = it + 1 == o.iterations ? 1.0 : 0.5;
      const bool move_patch = it % 2 == 0;
      Side& mover = move_patch ? pside : kside;
      const Side& other = move_patch ? kside : pside;
      const int window = o.window > 0 ? o.window : std::max(2, static_cast<int>(mover.loop.size()) / 12);
      snap_step(mover, other, w, radius, support, alpha, window, width);
    }
    report.max_gap = loop_gap(loop_points(kpos, kside.loop), loop_points(ppos, pside.loop));
    {
      Vec3 rim = Vec3::Zero();
      for (int v : hole.loop) rim += input.position[cut.source[v]];
      rim /= static_cast<double>(hole.loop.size());
      double area = 0.0;
      Vec3 centroid = Vec3::Zero();
      for (auto fh : pc.tri().faces()) {
        Vec3 p[3];
        int k = 0;
        for (auto vh : pc.tri().fv_range(fh)) p[k++] = ppos[pc_source[vh.idx()]];
        const double a = 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).norm();
        area += a;
        centroid += a * (p[0] + p[1] + p[2]) / 3.0;
      }
      if (area > 0) centroid /= area;
      const Vec3 was = hole.centroid - rim, now = centroid - rim;
      const double len = was.norm() * now.norm();
      report.direction_deg = len > 0 ? std::acos(std::clamp(was.dot(now) / len, -1.0, 1.0)) * 180.0 / M_PI : 0.0;
    }

    // Append the patch inside the seam and the bridge.
    const int offset = static_cast<int>(out.vertices.size());
    std::vector<int> local(patch_surface.num_vertices(), -1);
    for (std::size_t k = 0; k < pc_source.size(); ++k) local[pc_source[k]] = offset + static_cast<int>(k);
    part_offset_vertices[pi] = pc_source;
    out.vertices.resize(offset + pc_source.size());  // filled below
    // The two loops bound one surface only if they run opposite ways; a target oriented the other
    // way round (faces inward) is flipped here.
    auto vector_area = [](const std::vector<Vec3>& pts) {
      Vec3 a = Vec3::Zero();
      for (std::size_t k = 0; k < pts.size(); ++k) a += pts[k].cross(pts[(k + 1) % pts.size()]);
      return a;
    };
    const bool flip = vector_area(loop_points(kpos, kside.loop)).dot(vector_area(loop_points(ppos, pside.loop))) > 0;
    const TriMesh& pt = pc.tri();
    int seam_label = Labels::kNone;
    joined_rigid.resize(out.faces.size(), -1);
    for (auto fh : pt.faces()) {
      Tri t{};
      int k = 0;
      bool rigid = true;
      for (auto vh : pt.fv_range(fh)) {
        t[k++] = offset + vh.idx();
        const int u = pc_source[vh.idx()];
        rigid = rigid && ppos[u] == rigid_pos[u];
      }
      if (flip) std::swap(t[1], t[2]);
      out.faces.push_back(t);
      joined_rigid.push_back(rigid ? part_face_offset.back() + fh.idx() : -1);
      const int l = pc.has_labels() ? pc.face_label(fh.idx()) : Labels::kNone;
      const int mapped = l == Labels::kNone ? Labels::kNone : label_index(pc.label_names()[l]);
      labels.face.push_back(mapped);
      bridge_face.push_back(0);
      if (seam_label == Labels::kNone) seam_label = mapped;
    }
    std::vector<int> b;
    for (int v : pc_loops[0]) b.push_back(offset + v);
    if (flip) std::reverse(b.begin(), b.end());
    // Positions for the bridge choice: the kept part's and this patch's current ones.
    std::vector<Vec3> tmp(out.vertices.size());
    for (int v = 0; v < n_kept; ++v) tmp[v] = kpos[v];
    for (std::size_t k = 0; k < pc_source.size(); ++k) tmp[offset + k] = ppos[pc_source[k]];
    const auto strip = bridge_loops(hole.loop, b, tmp);
    for (const Tri& t : strip) {
      out.faces.push_back(t);
      labels.face.push_back(seam_label);
      bridge_face.push_back(1);
      bridge_seam.resize(out.faces.size(), -1);
      bridge_seam.back() = static_cast<int>(pi);
    }
    report.bridge_faces = static_cast<int>(strip.size());
    result.seams.push_back(report);
    part_face_offset.push_back(part_face_offset.back() + pc.num_faces());
  }
  // Final positions: the kept part as snapped, then each patch's.
  for (int v = 0; v < n_kept; ++v) out.vertices[v] = kpos[v];
  {
    int offset = n_kept;
    for (std::size_t pi = 0; pi < parts.size(); ++pi) {
      for (int u : part_offset_vertices[pi]) out.vertices[offset++] = part_pos[pi][u];
    }
  }

  result.timings.join_ms = ms_since(t_step);
  std::vector<char> seam_face = bridge_face;  // the band of the result (re-meshed, or the bridge)
  std::vector<char> changed_faces;            // faces the fusion made or moved (after the re-meshing)
  joined_rigid.resize(out.faces.size(), -1);
  std::vector<int> rigid_faces;  // per face: joined_rigid's id where it still is that face, else -1
  // The part a rigid face belongs to: the count leaves out pairs within one part's rigid faces.
  auto groups_of = [&](const std::vector<int>& rigid) {
    std::vector<int> group(rigid.size(), -1);
    for (std::size_t f = 0; f < rigid.size(); ++f) {
      if (rigid[f] < 0) continue;
      group[f] = static_cast<int>(std::upper_bound(part_face_offset.begin(), part_face_offset.end(), rigid[f]) -
                                  part_face_offset.begin()) -
                 1;
    }
    return group;
  };
  // The donor's own crossings (fingers that touch, a tail through a leg) come with the part. The
  // count leaves out the pairs of faces one part carries rigidly (they cross where the donor's
  // do), so of the donor's pairs only those with a face no longer carried rigidly are among the
  // counted ones.
  std::vector<std::vector<std::pair<int, int>>> donor_pairs;
  auto donor_outside_groups = [&](const std::vector<int>& rigid) {
    if (donor_pairs.empty()) {
      for (const Surface& s : new_parts) donor_pairs.push_back(self_intersecting_pairs(s));
    }
    std::vector<char> present(part_face_offset.back(), 0);
    for (int id : rigid) {
      if (id >= 0) present[id] = 1;
    }
    int n = 0;
    for (std::size_t pi = 0; pi < donor_pairs.size(); ++pi) {
      for (const auto& [a, b] : donor_pairs[pi]) {
        n += !(present[part_face_offset[pi] + a] && present[part_face_offset[pi] + b]);
      }
    }
    return n;
  };
  std::vector<int> crossing_faces;  // faces of the crossing pairs of the last count
  // The local repair of the crossings the fusion made (at most `repair_most`), on a copy: kept
  // when it leaves fewer (with `only_clean`, only when it leaves none). CGAL looks for crossings
  // among the crossing faces and a few rings around them (it re-checks its range at every step,
  // so the whole changed surface there would cost more than the repair itself); the count
  // afterwards covers every changed face. True when the result is clean.
  auto repair = [&](const std::vector<int>& crossing, bool only_clean) {
    if (!o.repair || result.self_intersections <= 0) return result.self_intersections == 0;
    result.donor_self_intersections = donor_outside_groups(rigid_faces);
    const int made = result.self_intersections - result.donor_self_intersections;
    if (made <= 0) return true;
    if (made > o.repair_most) return false;
    const auto t_repair = std::chrono::steady_clock::now();
    struct AddTime {
      std::chrono::steady_clock::time_point t0;
      double& to;
      ~AddTime() { to += ms_since(t0); }
    } add_time{t_repair, result.timings.repair_ms};
    const int nf = static_cast<int>(out.faces.size());
    std::vector<char> around(nf, 0);
    {
      const Csr incident = vertex_faces(out.faces, static_cast<int>(out.vertices.size()));
      std::vector<int> frontier;
      for (int f : crossing) {
        if (!around[f]) frontier.push_back(f);
        around[f] = 1;
      }
      for (int r = 0; r < kRepairRings && !frontier.empty(); ++r) {
        std::vector<int> next;
        for (int f : frontier) {
          for (int v : out.faces[f]) {
            for (int g : incident[v]) {
              if (!around[g]) {
                around[g] = 1;
                next.push_back(g);
              }
            }
          }
        }
        frontier = std::move(next);
      }
    }
    Surface s = out;
    std::vector<int> l = labels.face, rigid = rigid_faces;
    std::vector<char> band = seam_face, changed = changed_faces;
    try {
      repair_self_intersections(s, l, band, changed, rigid, around);
    } catch (const InputError&) {
      return false;  // the repair gave no manifold surface to count on: the fusion's result stays
    }
    // Every crossing pair left that the count takes (one face changed) has a face the repair made
    // or moved, or is a pair that crossed before and that the repair left as it was, with a
    // changed face among the old crossing faces: counting the pairs of those faces finds all of
    // them, and nothing else.
    std::vector<char> recount(s.faces.size(), 1);
    {
      std::unordered_map<FaceCorners, char, FaceCornersHash> before;
      before.reserve(2 * out.faces.size());
      std::vector<char> was_crossing(out.faces.size(), 0);
      for (int f : crossing) was_crossing[f] = 1;
      for (std::size_t f = 0; f < out.faces.size(); ++f) before.emplace(corners_of(out, f), was_crossing[f]);
      for (std::size_t f = 0; f < s.faces.size(); ++f) {
        const auto it = before.find(corners_of(s, f));
        recount[f] = it == before.end() || (it->second && changed[f]);
      }
    }
    const int left = count_self_intersections(s, recount, groups_of(rigid));
    const int donor = left > 0 ? donor_outside_groups(rigid) : 0;
    if (left - donor >= made || (only_clean && left - donor > 0)) return false;
    result.repaired = result.self_intersections - left;
    result.self_intersections = left;
    result.donor_self_intersections = donor;
    out = std::move(s);
    labels.face = std::move(l);
    rigid_faces = std::move(rigid);
    seam_face = std::move(band);
    changed_faces = std::move(changed);
    return left - donor <= 0;
  };
  if (o.remesh) {
    // The band: each seam's bridge and `rings` rings on either side. A band too narrow to undo a
    // fold (faces crossing near the seam) is widened, twice at most, from the un-remeshed
    // surface; only the seams the crossings are near are widened, the others keep their band.
    bridge_seam.resize(out.faces.size(), -1);
    const int nv = static_cast<int>(out.vertices.size());
    std::vector<int> seeds, seam_of(nv, -1);  // seam_of: the seam whose bridge is fewest rings away
    for (std::size_t f = 0; f < out.faces.size(); ++f) {
      if (!bridge_face[f]) continue;
      for (int v : out.faces[f]) {
        if (seam_of[v] < 0) seeds.push_back(v);
        seam_of[v] = bridge_seam[f];
      }
    }
    std::sort(seeds.begin(), seeds.end());
    // Vertex rings through faces, without building a mesh.
    const Csr incident = vertex_faces(out.faces, nv);
    std::vector<int> ring_of(nv, -1);
    std::vector<int> frontier = seeds;
    for (int v : seeds) ring_of[v] = 0;
    int reached = 0;
    auto grow_to = [&](int rings) {
      for (; reached < rings; ++reached) {
        std::vector<int> next;
        for (int v : frontier) {
          for (int f : incident[v]) {
            for (int w : out.faces[f]) {
              if (ring_of[w] < 0) {
                ring_of[w] = reached + 1;
                seam_of[w] = seam_of[v];
                next.push_back(w);
              }
            }
          }
        }
        frontier = std::move(next);
      }
    };
    const Surface joined_surface = out;
    const std::vector<int> joined_labels = labels.face;
    // The faces of the joined surface that are input faces where they were (kept faces whose
    // vertices the soft ICP did not move): the rest (patches, bridge, moved kept faces) is new.
    const int n_kept_faces = static_cast<int>(kn.faces.size());
    std::vector<char> joined_new(joined_surface.faces.size(), 1);
    for (int f = 0; f < n_kept_faces; ++f) {
      const Tri& t = joined_surface.faces[f];
      bool same = true;
      for (int v : t) same = same && joined_surface.vertices[v] == input.position[cut.source[v]];
      joined_new[f] = !same;
    }
    std::vector<int> origin;
    std::vector<int> seam_rings(parts.size(), std::max(0, o.seam_rings));
    for (int attempt = 0;; ++attempt) {
      const int rings = seam_rings.empty() ? 0 : *std::max_element(seam_rings.begin(), seam_rings.end());
      out = joined_surface;
      labels.face = joined_labels;
      grow_to(rings);
      std::vector<char> band(out.faces.size(), 0);
      double length = 0.0;
      int edges = 0;
      for (std::size_t f = 0; f < out.faces.size(); ++f) {
        const Tri& t = out.faces[f];
        auto near = [&](int v) { return ring_of[v] >= 0 && ring_of[v] <= seam_rings[seam_of[v]]; };
        band[f] = bridge_face[f] || (near(t[0]) && near(t[1]) && near(t[2]));
        if (band[f] && !bridge_face[f]) {
          for (int k = 0; k < 3; ++k) length += (out.vertices[t[k]] - out.vertices[t[(k + 1) % 3]]).norm();
          edges += 3;
        }
      }
      SeamRemeshOptions ro;
      ro.edge_length = edges > 0 ? length / edges : edge;
      ro.iterations = o.remesh_iterations;
      ++result.timings.attempts;
      t_step = std::chrono::steady_clock::now();
      result.faired_vertices = remesh_seam(out, labels.face, band, ro, &seam_face, &origin);
      result.timings.remesh_ms += ms_since(t_step);
      result.seam_rings = rings;
      // Only pairs with a changed face are tested, each changed face against every face (a box
      // intersection). A face is unchanged when it is an input face with its vertices where the
      // input has them: two unchanged faces have the input's positions and share the vertices
      // they share in the input (the kept numbering is one-to-one), so they intersect here if
      // and only if they did in the input; nothing the fusion does, and no wider band, changes
      // such a pair. So the count is every pair the fusion can have made, and the surface is
      // free of intersections when this is 0 and the input was (check_surface counts all pairs).
      // A new part's face carried rigidly and left as it was by the re-meshing keeps its id.
      std::vector<char>& changed = changed_faces;
      changed.assign(out.faces.size(), 1);
      rigid_faces.assign(out.faces.size(), -1);
      for (std::size_t f = 0; f < out.faces.size(); ++f) {
        const int g = origin[f];
        if (g < 0 || (joined_new[g] && joined_rigid[g] < 0)) continue;
        bool same = true;
        for (int k = 0; k < 3; ++k) {
          same = same && out.vertices[out.faces[f][k]] == joined_surface.vertices[joined_surface.faces[g][k]];
        }
        if (!joined_new[g]) {
          changed[f] = !same;
        } else if (same) {
          rigid_faces[f] = joined_rigid[g];
        }
      }
      t_step = std::chrono::steady_clock::now();
      std::vector<int> crossing;
      result.self_intersections = count_self_intersections(out, changed, groups_of(rigid_faces), &crossing);
      result.timings.intersections_ms += ms_since(t_step);
      crossing_faces = crossing;
      if (attempt >= 2 || rings == 0 || result.self_intersections == 0) break;
      if (result.self_intersections <= kRepairBeforeWidening && repair(crossing, true)) break;
      // Each crossing face widens the seam whose bridge is nearest to it.
      std::vector<char> widen(parts.size(), 0);
      for (int f : crossing) {
        Vec3 c = Vec3::Zero();
        for (int v : out.faces[f]) c += out.vertices[v] / 3.0;
        double best = std::numeric_limits<double>::infinity();
        int seam = -1;
        for (int v : seeds) {
          const double d = (joined_surface.vertices[v] - c).squaredNorm();
          if (d < best) {
            best = d;
            seam = seam_of[v];
          }
        }
        if (seam >= 0) widen[seam] = 1;
      }
      for (std::size_t k = 0; k < parts.size(); ++k) {
        if (widen[k]) seam_rings[k] *= 2;
      }
    }
  }
  // What the widest band left: repaired locally (the faces around each crossing re-filled).
  if (result.self_intersections > 0) repair(crossing_faces, false);
  t_step = std::chrono::steady_clock::now();
  Mesh joined = Mesh::from_surface(out, "fused mesh");
  if (!labels.names.empty()) {
    merge_stray_labels(joined, labels.face, seam_face);
    joined.set_labels(labels);
  }
  measure_seam(joined, seam_face, result);
  result.mesh = std::move(joined);
  result.timings.finish_ms = ms_since(t_step);
  return result;
}

}  // namespace graft::transfer
