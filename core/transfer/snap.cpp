// The soft ICP of the fusion: point pairs across a seam, local rigid transforms indexed by the
// seam, and the alternating steps that snap the two sides together.
#include "core/transfer/snap.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <queue>
#include <unordered_map>

namespace graft::transfer::detail {

namespace {

double smoothstep(double x) {
  x = std::clamp(x, 0.0, 1.0);
  return x * x * (3.0 - 2.0 * x);
}

double point_segment(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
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

int best_match(const MatchWeights& w, double radius, const SnapSide& from, int u, const SnapSide& to,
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
void snap_step(SnapSide& mover, const SnapSide& other, const MatchWeights& w, double radius, double support,
               double alpha, int window, double max_pair) {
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
      weight = smoothstep(1.0 - mover.dist[u] / support);
    } else {
      continue;
    }
    const Similarity& t = transforms[mover.nearest[u]];
    pos[u] += alpha * weight * (t.apply(pos[u]) - pos[u]);
  }
}

}  // namespace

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

void soft_icp(SnapSide& patch, SnapSide& kept, const MatchWeights& weights, int iterations, double elasticity,
              int window, double width, double edge, double radius) {
  // The parts move alternately, each half-way (all the way on the last step), by local rigid
  // transforms whose weight decays from the seam over a shrinking support.
  for (int it = 0; it < iterations; ++it) {
    const double support = std::max(width * std::pow(1.0 - std::clamp(elasticity, 0.0, 1.0), it), edge);
    const double alpha = it + 1 == iterations ? 1.0 : 0.5;
    const bool move_patch = it % 2 == 0;
    SnapSide& mover = move_patch ? patch : kept;
    const SnapSide& other = move_patch ? kept : patch;
    const int w = window > 0 ? window : std::max(2, static_cast<int>(mover.loop.size()) / 12);
    snap_step(mover, other, weights, radius, support, alpha, w, width);
  }
}

void kept_dijkstra(const Cut& cut, const KeptNumbering& kn, const std::vector<int>& sources, std::vector<double>& dist,
                   std::vector<int>& nearest, double limit) {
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

}  // namespace graft::transfer::detail
