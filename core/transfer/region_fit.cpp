#include "core/transfer/region_fit.hpp"

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <queue>

namespace graft::transfer {

namespace {

// One part as a small graph of its own: the vertices of a face set, their areas, positions and
// descriptor rows, and the distance of each from the part's rim along its edges. Built from the
// faces alone, so the rest of the mesh (often 20x larger) is never walked.
struct RegionPart {
  std::vector<int> feature;  // local vertex -> row of the mesh's Features
  std::vector<Vec3> position;
  std::vector<double> area;
  std::vector<double> depth;  // from the rim, as a fraction of the deepest vertex
  double total_area = 0.0;
};

class PartBuilder {
 public:
  explicit PartBuilder(const Features& f) : f_(f), index_(f.position.size(), -1) {}
  int local(int v) {
    int& l = index_[v];
    if (l < 0) {
      l = static_cast<int>(part_.feature.size());
      part_.feature.push_back(v);
      part_.position.push_back(f_.position[v]);
      part_.area.push_back(0.0);
    }
    return l;
  }
  void add_face(int a, int b, int c) {
    const int l[3] = {local(a), local(b), local(c)};
    const Vec3& p0 = part_.position[l[0]];
    const double area = 0.5 * (part_.position[l[1]] - p0).cross(part_.position[l[2]] - p0).norm();
    for (int k = 0; k < 3; ++k) {
      part_.area[l[k]] += area / 3.0;
      half_edges_.push_back({l[k], l[(k + 1) % 3]});
    }
    part_.total_area += area;
  }
  // Multi-source Dijkstra from `rim` (mesh vertex ids), then depth normalized to [0, 1].
  RegionPart finish(const std::vector<int>& rim) {
    const int n = static_cast<int>(part_.feature.size());
    // Both directions of every face edge, as adjacency lists in one array (CSR).
    std::vector<int> first(n + 1, 0), next(2 * half_edges_.size());
    for (const auto& [u, w] : half_edges_) {
      ++first[u + 1];
      ++first[w + 1];
    }
    for (int u = 0; u < n; ++u) first[u + 1] += first[u];
    {
      std::vector<int> fill(first.begin(), first.end() - 1);
      for (const auto& [u, w] : half_edges_) {
        next[fill[u]++] = w;
        next[fill[w]++] = u;
      }
    }
    part_.depth.assign(n, std::numeric_limits<double>::infinity());
    using Item = std::pair<double, int>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
    for (int v : rim) {
      const int l = index_[v];
      if (l < 0) continue;
      part_.depth[l] = 0.0;
      queue.push({0.0, l});
    }
    while (!queue.empty()) {
      const auto [d, u] = queue.top();
      queue.pop();
      if (d > part_.depth[u]) continue;
      for (int k = first[u]; k < first[u + 1]; ++k) {
        const int w = next[k];
        const double dw = d + (part_.position[u] - part_.position[w]).norm();
        if (dw < part_.depth[w]) {
          part_.depth[w] = dw;
          queue.push({dw, w});
        }
      }
    }
    double deepest = 0.0;
    for (double d : part_.depth) {
      if (std::isfinite(d)) deepest = std::max(deepest, d);
    }
    for (double& d : part_.depth) d = std::isfinite(d) && deepest > 0 ? d / deepest : 1.0;
    return std::move(part_);
  }

 private:
  const Features& f_;
  std::vector<int> index_;  // mesh vertex -> local, -1 outside the part
  std::vector<std::pair<int, int>> half_edges_;
  RegionPart part_;
};

// The first index k of the least a[k] + b[k] over n > 0 entries (what adding b to a and taking
// Eigen's minCoeff index gives: the same sums, the first of equal least ones). Four interleaved
// runs, each keeping its own first least, then the least of the four (the lowest index on a tie):
// one run's compare-and-select chain waits on the last compare, four overlap. This is most of the
// descriptor pairs' cost (2048 candidates for each of 256 samples per part).
Eigen::Index first_least_sum(const double* a, const double* b, Eigen::Index n) {
  constexpr int kRuns = 4;
  double least[kRuns];
  Eigen::Index at[kRuns];
  const Eigen::Index head = std::min<Eigen::Index>(kRuns, n);
  for (Eigen::Index r = 0; r < head; ++r) {
    least[r] = a[r] + b[r];
    at[r] = r;
  }
  Eigen::Index k = head;
  for (; k + kRuns <= n; k += kRuns) {
    for (int r = 0; r < kRuns; ++r) {
      const double s = a[k + r] + b[k + r];
      if (s < least[r]) {
        least[r] = s;
        at[r] = k + r;
      }
    }
  }
  for (int r = 0; k < n; ++k, ++r) {
    const double s = a[k] + b[k];
    if (s < least[r]) {
      least[r] = s;
      at[r] = k;
    }
  }
  Eigen::Index best = 0;
  for (Eigen::Index r = 1; r < head; ++r) {
    if (least[r] < least[best] || (least[r] == least[best] && at[r] < at[best])) best = r;
  }
  return at[best];
}

Vec3 rim_center(const std::vector<Vec3>& pts) {
  Vec3 c = Vec3::Zero();
  for (const auto& p : pts) c += p;
  return pts.empty() ? c : Vec3(c / static_cast<double>(pts.size()));
}

// Up to `most` points of a part, spread by a stride over its vertices.
std::vector<Vec3> spread(const RegionPart& p, int most) {
  std::vector<Vec3> out;
  const std::size_t n = p.position.size();
  const std::size_t step = std::max<std::size_t>(1, (n + most - 1) / std::max(1, most));
  for (std::size_t u = 0; u < n; u += step) out.push_back(p.position[u]);
  return out;
}

// Exact nearest points in a small fixed point set, by Orchard's walk (M. T. Orchard, 1991, "A fast
// nearest-neighbor search algorithm", ICASSP): every point keeps its nearest others sorted by
// distance; a query starts at a guess (the ICP's last answer, which an iteration moves little)
// and steps to the first point of that list nearer to the query, until the list's points lie
// more than twice the best distance from the current point (by the triangle inequality, none
// beyond can be nearer). The ICP asks a few hundred points thousands of times; a scan costs
// each query the whole set, and a tree's descent costs more than this walk at these sizes.
// A query far from the set (twice its nearest distance beyond the whole list: a part's points
// that the other part does not cover, the early rounds) is answered by a scan, over blocks of 16
// points (sorted along the set's longest extent) whose boxes skip the far ones: half
// the walks' time went to those scans over every point. Hand-written rather than CGAL's k-d tree
// (Orthogonal_k_neighbor_search) because the answers must be exactly a scan's, ties included
// (the lowest index of equal distances), and these sets are 160 points.
class NearestInCloud {
 public:
  explicit NearestInCloud(const std::vector<Vec3>& pts)
      : p_(pts), k_(std::min<int>(kListed, std::max<int>(0, static_cast<int>(pts.size()) - 1))) {
    const int n = static_cast<int>(p_.size());
    list_.resize(static_cast<std::size_t>(n) * k_);
    // Each point's k_ nearest others, least (squared distance, index) first: the same lists as
    // sorting every (distance, index) pair, from fewer pairs. The distances are computed once per
    // pair (the matrix is symmetric). Point i's k_-th distance is at most r_j + |p_i - p_j| for
    // any j whose k_-th distance r_j is known (the ball around i of that radius holds j's k_
    // nearest and j itself: k_ others), so only the pairs within the least such bound are
    // selected from (every pair for the first point).
    const auto nn = static_cast<std::size_t>(n);
    std::vector<double> d2(nn * nn, 0.0), d(nn * nn, 0.0), kth(nn, 0.0);
    for (int i = 0; i < n; ++i) {
      for (int j = i + 1; j < n; ++j) {
        const double s = (p_[i] - p_[j]).squaredNorm();
        d2[i * nn + j] = d2[j * nn + i] = s;
        d[i * nn + j] = d[j * nn + i] = std::sqrt(s);
      }
    }
    std::vector<std::pair<double, int>> near(nn);
    for (int i = 0; i < n && k_ > 0; ++i) {
      const double* si = d2.data() + i * nn;
      const double* di = d.data() + i * nn;
      double reach = std::numeric_limits<double>::infinity();
      for (int j = 0; j < i; ++j) reach = std::min(reach, kth[j] + di[j]);
      // A relative margin for the rounding of the roots and the sums.
      reach *= 1.0 + 1e-9;
      int m = 0;
      for (int j = 0; j < n; ++j) {
        near[m] = {si[j], j};
        m += (j != i && di[j] <= reach) ? 1 : 0;
      }
      if (m < k_) {  // not reached with the margin; kept for safety: every pair
        m = 0;
        for (int j = 0; j < n; ++j) {
          if (j != i) near[m++] = {si[j], j};
        }
      }
      std::nth_element(near.begin(), near.begin() + (k_ - 1), near.begin() + m);
      std::sort(near.begin(), near.begin() + k_);
      auto* l = list_.data() + static_cast<std::ptrdiff_t>(i) * k_;
      for (int k = 0; k < k_; ++k) l[k] = {std::sqrt(near[k].first), near[k].second};
      kth[i] = l[k_ - 1].first;
    }
    build_blocks();
  }
  // The nearest point to `q` (index), its squared distance in `d2`; `guess`: where to start.
  int nearest(const Vec3& q, int guess, double& d2) const {
    int at = guess;
    d2 = (p_[at] - q).squaredNorm();
    for (;;) {
      const double reach = 2.0 * std::sqrt(d2);
      const std::pair<double, int>* l = list_.data() + static_cast<std::ptrdiff_t>(at) * k_;
      int step = -1;
      bool bounded = false;
      for (int m = 0; m < k_; ++m) {
        if (l[m].first > reach) {
          bounded = true;
          break;
        }
        const double d = (p_[l[m].second] - q).squaredNorm();
        if (d < d2) {
          d2 = d;
          step = l[m].second;
          break;
        }
      }
      if (step >= 0) {
        at = step;
        continue;
      }
      if (!bounded && k_ + 1 < static_cast<int>(p_.size())) scan(q, at, d2);
      return at;
    }
  }

 private:
  // The points in blocks of kBlock along the axis of their box's largest extent, each block with
  // its box, for the scan below.
  void build_blocks() {
    const std::size_t n = p_.size();
    if (n == 0) return;
    Vec3 lo = p_[0], hi = p_[0];
    for (const auto& p : p_) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    int axis = 0;
    (hi - lo).maxCoeff(&axis);
    std::vector<int> order(n);
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(),
              [&](int u, int v) { return p_[u][axis] < p_[v][axis] || (p_[u][axis] == p_[v][axis] && u < v); });
    for (std::size_t base = 0; base < n; base += kBlock) {
      Block b;
      b.first = static_cast<int>(base);
      b.last = static_cast<int>(std::min(n, base + kBlock));
      b.lo = b.hi = p_[order[b.first]];
      for (int k = b.first; k < b.last; ++k) {
        b.lo = b.lo.cwiseMin(p_[order[k]]);
        b.hi = b.hi.cwiseMax(p_[order[k]]);
      }
      blocks_.push_back(b);
    }
    for (int u : order) {
      index_.push_back(u);
      x_.push_back(p_[u][0]);
      y_.push_back(p_[u][1]);
      z_.push_back(p_[u][2]);
    }
  }
  // What a scan over every point in index order gives, started at (at, d2) and taking each
  // strictly nearer point: the lowest index of the least distance below d2, else `at`. A block
  // whose box lies farther than the best distance so far (with a margin for the rounding) holds
  // no point that could be taken, and is skipped. The distances are summed in squaredNorm's
  // order: the same values as the scan's.
  void scan(const Vec3& q, int& at, double& d2) const {
    const int start = at;
    for (const Block& b : blocks_) {
      // The squared distance from q to the block's box: no point of it is nearer.
      double gap = 0.0;
      for (int c = 0; c < 3; ++c) {
        const double below = b.lo[c] - q[c], above = q[c] - b.hi[c];
        const double g = below > 0 ? below : (above > 0 ? above : 0.0);
        gap += g * g;
      }
      if (gap * (1.0 - 1e-9) > d2) continue;
      for (int k = b.first; k < b.last; ++k) {
        const double dx = x_[k] - q[0], dy = y_[k] - q[1], dz = z_[k] - q[2];
        const double d = (dx * dx + dy * dy) + dz * dz;
        const int j = index_[k];
        if (d < d2 || (d == d2 && at != start && j < at)) {
          d2 = d;
          at = j;
        }
      }
    }
  }
  struct Block {
    Vec3 lo, hi;              // its points' box
    int first = 0, last = 0;  // its points' places in index_
  };
  static constexpr std::size_t kBlock = 16;
  std::vector<Block> blocks_;
  std::vector<int> index_;         // the points in block order
  std::vector<double> x_, y_, z_;  // their coordinates, by column
  // Neighbours listed per point. The walk is exact with any list (a list that ends inside the
  // bound falls back to the blocks' scan); a shorter list is cheaper to select, its walks fall
  // back more often. On fourleg-legs' 4 fits (CPU): 16 listed 9.3 ms, 12 listed 9.4 (blocks of
  // 16 both); blocks of 8, 9.9.
  static constexpr int kListed = 16;
  std::vector<Vec3> p_;
  int k_;
  std::vector<std::pair<double, int>> list_;  // per point, its k_ nearest others: (distance, index)
};

// Rigid ICP of the two parts' point sets from `start` turned round the part's axis in `twists`
// steps.
// `pairs_src`, `pairs_dst`, `pairs_w`: the fit's weighted pairs (bands and kept descriptor pairs),
// whose residual under each run says how well it keeps the meaning in place.
Similarity shape_icp(const RegionPart& removed, const RegionPart& added, const std::vector<Vec3>& loop_pts,
                     const Similarity& start, double scale, const RegionFitOptions& o,
                     const std::vector<Vec3>& pairs_src, const std::vector<Vec3>& pairs_dst,
                     const std::vector<double>& pairs_w, RegionFit& fit) {
  const std::vector<Vec3> a = spread(removed, o.shape_samples);  // input coordinates
  const std::vector<Vec3> b = spread(added, o.shape_samples);    // target coordinates
  const Vec3 rim = rim_center(loop_pts);
  Vec3 removed_centroid = Vec3::Zero();
  for (std::size_t u = 0; u < removed.position.size(); ++u) removed_centroid += removed.area[u] * removed.position[u];
  removed_centroid /= std::max(removed.total_area, 1e-300);
  Vec3 added_centroid = Vec3::Zero();
  for (std::size_t u = 0; u < added.position.size(); ++u) added_centroid += added.area[u] * added.position[u];
  added_centroid /= std::max(added.total_area, 1e-300);
  auto direction = [&](const Similarity& t) {
    const Vec3 d = t.apply(added_centroid) - rim;
    return d.norm() > 0 ? Vec3(d.normalized()) : d;
  };
  const Vec3 goal = direction(start);
  Vec3 axis = removed_centroid - rim;
  axis = axis.norm() > 0 ? Vec3(axis.normalized()) : goal;
  const int twists = std::max(1, o.twists);
  Similarity best = start;
  double best_distance = std::numeric_limits<double>::infinity();
  struct Run {
    Similarity transform;
    double shape, meaning;
    int twist;
  };
  std::vector<Run> runs;
  std::vector<Vec3> src, dst;
  std::vector<double> w;
  // Both sets stay fixed in their own frames: b's nearest to a point of a is found by taking
  // that point into b's frame (the transform is a similarity, so nearness is kept).
  const NearestInCloud in_a(a), in_b(b);
  std::vector<int> a_to_b(a.size(), 0), b_to_a(b.size(), 0);
  for (int k = 0; k < twists; ++k) {
    const Eigen::Matrix3d r = Eigen::AngleAxisd(2.0 * M_PI * k / twists, axis).toRotationMatrix();
    Similarity t = start;
    t.rotation = r * start.rotation;
    t.translation = r * (start.translation - rim) + rim;
    double mean = std::numeric_limits<double>::infinity();
    for (int it = 0; it <= o.shape_iterations; ++it) {
      // Pairs both ways (each part's points to the other's nearest), the worst fifth dropped:
      // one-way pairs let a smaller part slide inside a larger one.
      const Eigen::Matrix3d back = t.rotation.transpose() / t.scale;
      std::vector<std::pair<double, std::pair<int, int>>> pairs;  // (d2, (a index, b index))
      pairs.reserve(a.size() + b.size());
      for (std::size_t i = 0; i < a.size(); ++i) {
        double d2;
        a_to_b[i] = in_b.nearest(back * (a[i] - t.translation), a_to_b[i], d2);
        pairs.push_back({d2 * t.scale * t.scale, {static_cast<int>(i), a_to_b[i]}});
      }
      for (std::size_t j = 0; j < b.size(); ++j) {
        double d2;
        b_to_a[j] = in_a.nearest(t.apply(b[j]), b_to_a[j], d2);
        pairs.push_back({d2, {b_to_a[j], static_cast<int>(j)}});
      }
      const std::size_t keep = std::max<std::size_t>(3, pairs.size() * 4 / 5);
      std::nth_element(pairs.begin(), pairs.begin() + static_cast<long>(std::min(keep, pairs.size()) - 1), pairs.end());
      double sum = 0.0;
      src.clear();
      dst.clear();
      w.clear();
      for (std::size_t k2 = 0; k2 < std::min(keep, pairs.size()); ++k2) {
        sum += std::sqrt(pairs[k2].first);
        src.push_back(b[pairs[k2].second.second]);
        dst.push_back(a[pairs[k2].second.first]);
        w.push_back(1.0);
      }
      mean = sum / static_cast<double>(std::max<std::size_t>(1, src.size()));
      if (it == o.shape_iterations) break;
      t = weighted_rigid(src, dst, w, scale);
    }
    const double turn = std::acos(std::clamp(direction(t).dot(goal), -1.0, 1.0)) * 180.0 / M_PI;
    if (turn > o.max_turn_deg) continue;
    double meaning = 0.0, total = 0.0;
    for (std::size_t i = 0; i < pairs_src.size(); ++i) {
      meaning += pairs_w[i] * (t.apply(pairs_src[i]) - pairs_dst[i]).norm();
      total += pairs_w[i];
    }
    runs.push_back({t, mean, total > 0 ? meaning / total : 0.0, k});
  }
  // The run that fits the shape best, unless others fit it about as well (within
  // `shape_tolerance`): then, of those, the one that keeps the pairs best. On a symmetric part (a
  // round cap) every turn fits the shape alike and the descriptors decide; where they mirror (a
  // hand's two sides) the shape decides.
  double least_shape = std::numeric_limits<double>::infinity();
  for (const auto& r : runs) least_shape = std::min(least_shape, r.shape);
  double best_meaning = std::numeric_limits<double>::infinity();
  for (const auto& r : runs) {
    if (r.shape > (1.0 + o.shape_tolerance) * least_shape || r.meaning >= best_meaning) continue;
    best_meaning = r.meaning;
    best = r.transform;
    best_distance = r.shape;
    fit.twist = r.twist;
  }
  fit.shape_distance = std::isfinite(best_distance) ? best_distance : 0.0;
  return best;
}

}  // namespace

Similarity weighted_rigid(const std::vector<Vec3>& src, const std::vector<Vec3>& dst, const std::vector<double>& weight,
                          double scale) {
  double total = 0.0;
  Vec3 ms = Vec3::Zero(), md = Vec3::Zero();
  for (std::size_t i = 0; i < src.size(); ++i) {
    total += weight[i];
    ms += weight[i] * src[i];
    md += weight[i] * dst[i];
  }
  Similarity out;
  out.scale = scale;
  if (total <= 0) return out;
  ms /= total;
  md /= total;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (std::size_t i = 0; i < src.size(); ++i) cov += weight[i] * (src[i] - ms) * (dst[i] - md).transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  if ((svd.matrixV() * svd.matrixU().transpose()).determinant() < 0) d(2, 2) = -1.0;  // no reflection
  out.rotation = svd.matrixV() * d * svd.matrixU().transpose();
  out.translation = md - scale * (out.rotation * ms);
  return out;
}

// The fit in its order (the two parts, the bands, the descriptor pairs, the trimmed rounds), marked
// below, over the samples and standardization every step shares.
// NOLINTNEXTLINE(readability-function-size): see above.
RegionFit fit_region(const Features& input, const Cut& cut, int hole, const Features& target, const Patch& patch,
                     int ring, double scale, const RegionFitOptions& o) {
  RegionFit fit;
  const Hole& h = cut.holes.at(hole);
  const TriMesh& it = cut.input->tri();

  // The removed part: the hole's faces, depth from its loop.
  PartBuilder removed_builder(input);
  for (int f : h.faces) {
    int v[3], k = 0;
    for (auto vh : it.fv_range(TriMesh::FaceHandle(f))) v[k++] = vh.idx();
    removed_builder.add_face(v[0], v[1], v[2]);
  }
  std::vector<int> loop_in;
  std::vector<Vec3> loop_pts;
  for (int v : h.loop) {
    loop_in.push_back(cut.source[v]);
    loop_pts.push_back(input.position[cut.source[v]]);
  }
  const RegionPart removed = removed_builder.finish(loop_in);

  // The new part: the patch inside the chosen ring, depth from that ring.
  PartBuilder new_builder(target);
  std::vector<int> ring_tg;
  std::vector<Vec3> ring_pts;
  for (const Tri& t : patch.tris) {
    if (patch.ring[t[0]] >= ring && patch.ring[t[1]] >= ring && patch.ring[t[2]] >= ring) {
      new_builder.add_face(patch.source[t[0]], patch.source[t[1]], patch.source[t[2]]);
    }
  }
  for (int u = 0; u < patch.num_vertices(); ++u) {
    if (patch.ring[u] == ring) {
      ring_tg.push_back(patch.source[u]);
      ring_pts.push_back(target.position[patch.source[u]]);
    }
  }
  const RegionPart added = new_builder.finish(ring_tg);
  if (removed.feature.size() < 4 || added.feature.size() < 4 || ring_pts.empty()) return fit;

  std::vector<Vec3> src, dst;  // new part (target coordinates) -> removed part (input coordinates)
  std::vector<double> weight;

  // The rim and the depth bands, weighted by the smaller of the two area shares.
  const int bands = std::max(1, o.bands);
  std::vector<double> area_in(bands, 0.0), area_tg(bands, 0.0);
  std::vector<Vec3> at_in(bands, Vec3::Zero()), at_tg(bands, Vec3::Zero());
  auto bin = [&](double d) { return std::min(bands - 1, static_cast<int>(d * bands)); };
  for (std::size_t u = 0; u < removed.feature.size(); ++u) {
    area_in[bin(removed.depth[u])] += removed.area[u];
    at_in[bin(removed.depth[u])] += removed.area[u] * removed.position[u];
  }
  for (std::size_t u = 0; u < added.feature.size(); ++u) {
    area_tg[bin(added.depth[u])] += added.area[u];
    at_tg[bin(added.depth[u])] += added.area[u] * added.position[u];
  }
  std::vector<double> band_w;
  src.push_back(rim_center(ring_pts));
  dst.push_back(rim_center(loop_pts));
  band_w.push_back(1.0 / (bands + 1));
  for (int b = 0; b < bands; ++b) {
    if (area_in[b] <= 0 || area_tg[b] <= 0) continue;
    src.push_back(at_tg[b] / area_tg[b]);
    dst.push_back(at_in[b] / area_in[b]);
    band_w.push_back(std::min(area_in[b] / removed.total_area, area_tg[b] / added.total_area));
    ++fit.band_pairs;
  }
  double band_total = 0.0;
  for (double w : band_w) band_total += w;
  for (double w : band_w) weight.push_back(o.band_weight * w / std::max(band_total, 1e-300));
  const std::size_t n_bands = src.size();

  // Descriptor pairs: the descriptor columns finite on both parts, standardized beside depth.
  const Eigen::MatrixXd& din = *input.descriptor;
  const Eigen::MatrixXd& dtg = *target.descriptor;
  std::vector<int> columns;
  for (Eigen::Index c = 0; c < din.cols() && c < dtg.cols(); ++c) {
    bool finite = true;
    for (std::size_t u = 0; finite && u < removed.feature.size(); ++u)
      finite = std::isfinite(din(removed.feature[u], c));
    for (std::size_t u = 0; finite && u < added.feature.size(); ++u) finite = std::isfinite(dtg(added.feature[u], c));
    if (finite) columns.push_back(static_cast<int>(c));
  }
  const int dims = static_cast<int>(columns.size());
  auto stride_sample = [](std::size_t n, int most) {
    std::vector<int> out;
    const std::size_t step = std::max<std::size_t>(1, (n + most - 1) / std::max(1, most));
    for (std::size_t u = 0; u < n; u += step) out.push_back(static_cast<int>(u));
    return out;
  };
  const std::vector<int> samples = stride_sample(removed.feature.size(), o.max_samples);
  const std::vector<int> candidates = stride_sample(added.feature.size(), o.max_candidates);
  // Features, standardized on the removed part: each block (descriptor, depth) has unit spread.
  auto features_of = [&](const RegionPart& p, const Eigen::MatrixXd& d, const std::vector<int>& rows) {
    std::vector<double> out(rows.size() * (dims + 1));
    for (std::size_t i = 0; i < rows.size(); ++i) {
      for (int c = 0; c < dims; ++c) out[i * (dims + 1) + c] = d(p.feature[rows[i]], columns[c]);
      out[i * (dims + 1) + dims] = p.depth[rows[i]];
    }
    return out;
  };
  std::vector<double> fs = features_of(removed, din, samples), fc = features_of(added, dtg, candidates);
  {
    std::vector<double> mean(dims + 1, 0.0);
    for (std::size_t i = 0; i < samples.size(); ++i) {
      for (int c = 0; c <= dims; ++c) mean[c] += fs[i * (dims + 1) + c] / static_cast<double>(samples.size());
    }
    double var_d = 0.0, var_z = 0.0;
    for (std::size_t i = 0; i < samples.size(); ++i) {
      for (int c = 0; c < dims; ++c) var_d += std::pow(fs[i * (dims + 1) + c] - mean[c], 2);
      var_z += std::pow(fs[i * (dims + 1) + dims] - mean[dims], 2);
    }
    const double sd = std::sqrt(std::max(var_d / samples.size(), 1e-24));
    const double sz = std::sqrt(std::max(var_z / samples.size(), 1e-24));
    for (auto* f : {&fs, &fc}) {
      for (std::size_t i = 0; i < f->size(); ++i)
        (*f)[i] /= (i % (dims + 1) == static_cast<std::size_t>(dims)) ? sz : sd;
    }
  }
  double sample_area = 0.0;
  for (int s : samples) sample_area += removed.area[s];
  // Nearest candidate per sample from one matrix product: |c|^2 - 2 c.s orders the candidates
  // as their squared distance to s does (|s|^2 is the same for all).
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
  const Eigen::Map<const RowMajor> fs_rows(fs.data(), static_cast<Eigen::Index>(samples.size()), dims + 1);
  const Eigen::Map<const RowMajor> fc_rows(fc.data(), static_cast<Eigen::Index>(candidates.size()), dims + 1);
  const Eigen::MatrixXd order = -2.0 * fc_rows * fs_rows.transpose();  // candidates x samples
  const Eigen::VectorXd norms = fc_rows.rowwise().squaredNorm();
  for (std::size_t i = 0; i < samples.size(); ++i) {
    const Eigen::Index arg =
        first_least_sum(order.col(static_cast<Eigen::Index>(i)).data(), norms.data(), norms.size());
    src.push_back(added.position[candidates[arg]]);
    dst.push_back(removed.position[samples[i]]);
    weight.push_back((1.0 - o.band_weight) * removed.area[samples[i]] / std::max(sample_area, 1e-300));
  }

  // Trimmed fit: the bands always count; each round keeps the descriptor pairs the last fit
  // explains best.
  std::vector<double> w = weight;
  Similarity t = weighted_rigid(src, dst, w, scale);
  const std::size_t n_pairs = src.size() - n_bands;
  const std::size_t kept = std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(o.keep * n_pairs)));
  std::vector<std::pair<double, std::size_t>> residual(n_pairs);
  for (int round = 0; round < o.rounds && n_pairs > 0; ++round) {
    for (std::size_t i = 0; i < n_pairs; ++i) {
      residual[i] = {(t.apply(src[n_bands + i]) - dst[n_bands + i]).squaredNorm(), i};
    }
    std::nth_element(residual.begin(), residual.begin() + static_cast<long>(kept - 1), residual.end());
    for (std::size_t i = 0; i < n_pairs; ++i) w[n_bands + i] = 0.0;
    double kept_weight = 0.0;
    for (std::size_t k = 0; k < kept; ++k) kept_weight += weight[n_bands + residual[k].second];
    for (std::size_t k = 0; k < kept; ++k) {
      const std::size_t i = residual[k].second;
      w[n_bands + i] = (1.0 - o.band_weight) * weight[n_bands + i] / std::max(kept_weight, 1e-300);
    }
    t = weighted_rigid(src, dst, w, scale);
  }
  double sq = 0.0, total = 0.0;
  for (std::size_t i = 0; i < src.size(); ++i) {
    if (w[i] <= 0) continue;
    sq += w[i] * (t.apply(src[i]) - dst[i]).squaredNorm();
    total += w[i];
  }
  fit.ok = true;
  fit.transform = shape_icp(removed, added, loop_pts, t, scale, o, src, dst, w, fit);
  fit.descriptor_pairs = static_cast<int>(std::min(kept, n_pairs));
  fit.rms = total > 0 ? std::sqrt(sq / total) : 0.0;
  return fit;
}

}  // namespace graft::transfer
