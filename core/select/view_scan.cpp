// The scan of one mesh's prepared arrays (MeshView) by an ellipsoid: q per vertex, cluster bounds
// that prune, the vertices inside, the sized sweep, and the connected regions of an answer.
#include "core/select/view_scan.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <algorithm>
#include <chrono>
#include <cstring>
#include <cmath>
#include <limits>
#include <queue>
#include <utility>
#include "core/mesh/topology.hpp"
#include "core/select/landmarks.hpp"
#include "core/util/error.hpp"

namespace graft::select::view_scan {

ScanTerms scan_terms(const MeshView& p, const Ellipsoid& e, AbsentLabel absent) {
  ScanTerms t;
  for (int i = 0; i < e.dims(); ++i) {
    if (!std::isfinite(e.axes[i])) continue;
    if (!p.present[i] && absent == AbsentLabel::Skip) continue;
    t.dims.push_back(i);
    t.center.push_back(static_cast<float>(e.center[i]));
    t.inv2.push_back(static_cast<float>(1.0 / (e.axes[i] * e.axes[i])));
  }
  return t;
}

void cap_scan_axes(ScanTerms& t, double cap) {
  if (cap <= 0.0) return;
  for (float& w : t.inv2) w = std::max(w, static_cast<float>(1.0 / (cap * cap)));
}

// The box of a mesh's descriptors misses the ellipsoid if even its closest point to the center
// has q >= 1: nothing inside, skip the mesh.
bool view_may_intersect(const MeshView& p, const ScanTerms& t) {
  if (t.dims.empty()) return false;  // no constrained label on this mesh: no evidence, nothing retrieved
  double q = 0.0;
  for (std::size_t k = 0; k < t.dims.size(); ++k) {
    const int i = t.dims[k];
    const double c = std::clamp(static_cast<double>(t.center[k]), p.lo[i], p.hi[i]);
    const double d = c - t.center[k];
    q += d * d * t.inv2[k];
  }
  return q < 1.0;
}

double view_q(const MeshView& p, const ScanTerms& t, int v) {
  double q = 0.0;
  const int slot = p.vertex_slot[v];
  for (std::size_t k = 0; k < t.dims.size(); ++k) {
    const float* col = p.column[static_cast<std::size_t>(t.dims[k])];
    const double d = static_cast<double>(col ? col[slot] : p.far) - t.center[k];
    q += d * d * t.inv2[k];
  }
  return q;
}

// No vertex of block `c` has a float q below this. The bound is the box's in double, lowered by
// far more than the float sum's rounding (a relative 2^-24 per term), so pruning never drops a
// vertex the full scan keeps.
double cluster_floor(const MeshView& p, const ScanTerms& t, long c) {
  double q = 0.0;
  for (std::size_t k = 0; k < t.dims.size(); ++k) {
    const std::size_t i = static_cast<std::size_t>(t.dims[k]);
    const double lo = p.cluster_lo[i] ? p.cluster_lo[i][c] : p.far;
    const double hi = p.cluster_hi[i] ? p.cluster_hi[i][c] : p.far;
    const double d = std::clamp(static_cast<double>(t.center[k]), lo, hi) - t.center[k];
    q += d * d * t.inv2[k];
  }
  return q * (1.0 - 1e-4) - 1e-30;
}

// Every q of slots [b, b + len) into q[0..len), in float, one column at a time (vectorized).
void block_q(const MeshView& p, const ScanTerms& t, long b, long len, float* q) {
  for (long j = 0; j < len; ++j) q[j] = 0.0f;
  for (std::size_t k = 0; k < t.dims.size(); ++k) {
    const float* col = p.column[static_cast<std::size_t>(t.dims[k])];
    const float c = t.center[k], w = t.inv2[k];
    if (col) {
      col += b;
      for (long j = 0; j < len; ++j) {
        const float d = col[j] - c;
        q[j] += d * d * w;
      }
    } else {
      const float d = p.far - c;
      for (long j = 0; j < len; ++j) q[j] += d * d * w;
    }
  }
}

// The q of one slot, with the same float operations as block_q, so the same q.
float slot_q(const MeshView& p, const ScanTerms& t, int slot) {
  float q = 0.0f;
  for (std::size_t k = 0; k < t.dims.size(); ++k) {
    const float* col = p.column[static_cast<std::size_t>(t.dims[k])];
    const float d = (col ? col[slot] : p.far) - t.center[k];
    q += d * d * t.inv2[k];
  }
  return q;
}

// Blocks of rows (one block per cluster): each block's q lives in L1 while the scanned columns
// stream through it once; blocks whose bounds keep them outside are not read (with `prune`);
// large meshes split their blocks over the threads.
std::vector<int> view_inside(const MeshView& p, const ScanTerms& t, bool prune) {
  constexpr long kBlock = semantic::kStoreClusterSize;
  constexpr long kChunk = 32 * kBlock;  // rows per parallel task
  const long n = p.n;
  const long chunks = (n + kChunk - 1) / kChunk;
  std::vector<std::vector<int>> found(static_cast<std::size_t>(chunks));
  auto scan = [&](long chunk) {
    std::vector<int>& out = found[static_cast<std::size_t>(chunk)];
    alignas(64) float q[kBlock];
    const long end = std::min(n, (chunk + 1) * kChunk);
    for (long b = chunk * kChunk; b < end; b += kBlock) {
      const long len = std::min(kBlock, end - b);
      if (prune && cluster_floor(p, t, b / kBlock) >= 1.0) continue;
      block_q(p, t, b, len, q);
      const int* members = p.cluster_vertices + b;
      for (long j = 0; j < len; ++j) {
        if (q[j] < 1.0f) out.push_back(members[j]);
      }
    }
  };
  if (chunks <= 1) {
    if (chunks == 1) scan(0);
  } else {
    tbb::parallel_for(long{0}, chunks, scan);
  }
  std::vector<int> out;
  if (chunks == 1) {
    out = std::move(found[0]);
  } else {
    for (auto& f : found) out.insert(out.end(), f.begin(), f.end());
  }
  std::sort(out.begin(), out.end());
  return out;
}

bool view_has_meaning(const MeshView& p, const Painted& painted) {
  if (painted.labels.empty()) return true;  // painted off every label: nothing to require
  for (int l : painted.labels) {
    if (l >= 0 && l < static_cast<int>(p.present.size()) && p.present[static_cast<std::size_t>(l)]) return true;
  }
  return false;
}

// connected_regions over the view's adjacency (the mesh's vv order, so the same regions in the
// same order). `vertices` and the regions are vertex indices; the walk is over slots.
std::vector<std::vector<int>> view_regions(const MeshView& p, const std::vector<int>& vertices) {
  std::vector<int> region(static_cast<std::size_t>(p.n), -2);  // by slot; -2: not in the set
  for (int v : vertices) region[static_cast<std::size_t>(p.vertex_slot[v])] = -1;
  std::vector<std::vector<int>> out;
  std::vector<int> stack;
  for (int first : vertices) {
    const int start = p.vertex_slot[first];
    if (region[static_cast<std::size_t>(start)] != -1) continue;
    const int id = static_cast<int>(out.size());
    out.emplace_back();
    region[static_cast<std::size_t>(start)] = id;
    stack.push_back(start);
    while (!stack.empty()) {
      const int v = stack.back();
      stack.pop_back();
      out[static_cast<std::size_t>(id)].push_back(p.cluster_vertices[v]);
      for (int k = p.adjacency_offset[v]; k < p.adjacency_offset[v + 1]; ++k) {
        const int w = p.adjacency[k];
        if (region[static_cast<std::size_t>(w)] == -1) {
          region[static_cast<std::size_t>(w)] = id;
          stack.push_back(w);
        }
      }
    }
    std::sort(out[static_cast<std::size_t>(id)].begin(), out[static_cast<std::size_t>(id)].end());
  }
  return out;
}

// Per-thread arrays of the sweep, by slot, kept between meshes at their defaults (parent -1, area
// 0, no group, no block computed) and reset only where a sweep touched them, so that a mesh costs
// what its answer touches, not its size.
struct SweepScratch {
  std::vector<int> parent, group_of;
  std::vector<double> area;
  std::vector<float> q;
  std::vector<char> known;  // q[v] computed
  std::vector<char> block_done;
  void reserve(long n, long blocks) {
    if (static_cast<long>(parent.size()) < n) {
      parent.resize(static_cast<std::size_t>(n), -1);
      group_of.resize(static_cast<std::size_t>(n), -1);
      area.resize(static_cast<std::size_t>(n), 0.0);
      q.resize(static_cast<std::size_t>(n), 0.0f);
      known.resize(static_cast<std::size_t>(n), 0);
    }
    if (static_cast<long>(block_done.size()) < blocks) block_done.resize(static_cast<std::size_t>(blocks), 0);
  }
};

SweepScratch& sweep_scratch() {
  thread_local SweepScratch s;
  return s;
}

// The sub-level sets of q, swept upwards with a union-find over the mesh's edges (a watershed):
// the first connected region to cover the needed area is the answer's core, and any other
// region that is already comparably large at that level is a further occurrence of the meaning
// (the descriptor cannot tell left from right, so both hands come up together). Each further
// occurrence then grows to the same size, lowest q first, so that all of them have the painted
// share of the mesh. Written here because no packaged library sweeps a vertex function's
// sub-level sets on a mesh graph (Boost's incremental components lack the area bookkeeping
// and the early stop).
//
// With `prune`, q is computed block by block in the order of the blocks' lower bounds, only until
// the vertices the sweep takes are known to be the lowest (the next block's bound lies above
// them), and for the neighbours the growth reaches. The vertices taken, their order (q, then
// index) and so the regions are those of the full scan.
// The sweep and its occurrences (marked below) share the blocks' bounds, the per-vertex q and the
// scratch arrays that keep a query from allocating.
// NOLINTNEXTLINE(readability-function-size): see above.
std::vector<std::vector<int>> view_sized(const MeshView& p, const ScanTerms& t, const Painted& painted,
                                         const AnswerOptions& o, bool prune) {
  // Everything below is by slot (a block's slots are consecutive, and so are their values and
  // neighbour lists); the vertex index of slot k is p.cluster_vertices[k], used to break ties in q
  // as the vertex order does, and for the answer.
  const long n = p.n;
  if (n == 0) return {};
  constexpr long kBlock = semantic::kStoreClusterSize;
  const double need = std::clamp(painted.share * o.scale / std::max(painted.pieces, 1), 0.0, 1.0) * p.total_area;
  SweepScratch& s = sweep_scratch();
  const long blocks = (n + kBlock - 1) / kBlock;
  s.reserve(n, blocks);
  float* q = s.q.data();
  const int* vertex_of = p.cluster_vertices;
  std::vector<long> computed;
  std::vector<int> singles;  // slots computed one by one (neighbours the growth reaches)
  // keep_to_labels: a vertex off every painted label is taken last.
  const bool keep = o.keep_to_labels && !painted.labels.empty();
  auto off_labels = [&](int k) {
    for (int l : painted.labels) {
      const float* col = l < static_cast<int>(p.column.size()) ? p.column[static_cast<std::size_t>(l)] : nullptr;
      if (col && col[k] <= 0.0f) return false;
    }
    return true;
  };
  auto compute = [&](long c) {
    if (s.block_done[static_cast<std::size_t>(c)]) return false;
    s.block_done[static_cast<std::size_t>(c)] = 1;
    computed.push_back(c);
    const long b = c * kBlock, len = std::min(kBlock, n - b);
    block_q(p, t, b, len, q + b);
    std::memset(s.known.data() + b, 1, static_cast<std::size_t>(len));
    if (keep) {
      for (long k = b; k < b + len; ++k) {
        if (off_labels(static_cast<int>(k))) q[k] = std::numeric_limits<float>::infinity();
      }
    }
    return true;
  };
  auto ensure_q = [&](int k) {
    if (s.known[static_cast<std::size_t>(k)]) return;
    s.known[static_cast<std::size_t>(k)] = 1;
    singles.push_back(k);
    q[k] = keep && off_labels(k) ? std::numeric_limits<float>::infinity() : slot_q(p, t, k);
  };
  auto by_q = [&](int a, int b) { return q[a] < q[b] || (q[a] == q[b] && vertex_of[a] < vertex_of[b]); };
  // Blocks by their lower bound; without pruning every block is computed at once.
  std::vector<std::pair<double, long>> floors;
  std::vector<int> pool;  // computed slots not yet taken
  if (prune) {
    floors.reserve(static_cast<std::size_t>(blocks));
    for (long c = 0; c < blocks; ++c) floors.emplace_back(cluster_floor(p, t, c), c);
    std::sort(floors.begin(), floors.end());
  } else {
    for (long c = 0; c < blocks; ++c) compute(c);
    pool.resize(static_cast<std::size_t>(n));
    for (long k = 0; k < n; ++k) pool[static_cast<std::size_t>(k)] = static_cast<int>(k);
  }
  std::size_t next = 0;  // next block of `floors`
  auto add_block = [&](long c) {
    if (!compute(c)) return;
    for (long k = c * kBlock; k < std::min(n, (c + 1) * kBlock); ++k) pool.push_back(static_cast<int>(k));
  };
  std::vector<int> order;  // the slots taken, lowest q first
  auto find = [&](int v) {
    while (s.parent[v] != v) {
      s.parent[v] = s.parent[s.parent[v]];
      v = s.parent[v];
    }
    return v;
  };
  // Only the lowest-q vertices take part: a count for about one and a half times the needed area,
  // doubled until the sweep completes. The vertices are taken in the same order whatever the
  // batches, so the count changes the cost only: a compact core completes within the first batch,
  // and every vertex counted beyond it is computed, selected and sorted for nothing.
  long m = std::min<long>(n, static_cast<long>(1.5 * n * need / std::max(p.total_area, 1e-300)) + 64);
  int core = -1;
  long added = 0;
  while (core < 0) {
    const std::size_t want = static_cast<std::size_t>(m) - order.size();
    if (prune) {
      // Blocks join until the `want`-th lowest of the pool is below every block left.
      // (The `want`-th lowest is below a bound iff `want` of the pool are: a count, cheaper than
      // a selection after every block.)
      while (next < floors.size()) {
        if (pool.size() >= want) {
          const double bound = floors[next].first;
          std::size_t below = 0;
          for (int v : pool) below += q[v] < bound ? 1 : 0;
          if (below >= want) break;
        }
        add_block(floors[next++].second);
      }
    }
    std::nth_element(pool.begin(), pool.begin() + static_cast<long>(want - 1), pool.end(), by_q);
    std::sort(pool.begin(), pool.begin() + static_cast<long>(want), by_q);
    order.insert(order.end(), pool.begin(), pool.begin() + static_cast<long>(want));
    pool.erase(pool.begin(), pool.begin() + static_cast<long>(want));
    for (; added < m && core < 0; ++added) {
      // The vertices come in order of q, and the sweep waits on memory for each one's area and
      // neighbours. Fetch them a few vertices ahead: the same work, overlapped. (Neighbour lists
      // and the scratch are by slot, so those of one block share cache lines.)
      constexpr long kAhead = 16;
      if (added + kAhead < static_cast<long>(order.size())) {
        const int u = order[static_cast<std::size_t>(added + kAhead)];
        __builtin_prefetch(p.areas + vertex_of[u]);
        __builtin_prefetch(p.adjacency_offset + u);
      }
      if (added + kAhead / 2 < static_cast<long>(order.size())) {
        const int u = order[static_cast<std::size_t>(added + kAhead / 2)];
        __builtin_prefetch(p.adjacency + p.adjacency_offset[u]);
      }
      const int v = order[static_cast<std::size_t>(added)];
      s.parent[v] = v;
      s.area[v] = p.areas[vertex_of[v]];
      for (int k = p.adjacency_offset[v]; k < p.adjacency_offset[v + 1]; ++k) {
        const int w = p.adjacency[k];
        if (s.parent[w] < 0) continue;
        const int a = find(v), b = find(w);
        if (a == b) continue;
        s.parent[a] = b;
        s.area[b] += s.area[a];
      }
      if (s.area[find(v)] >= need) core = find(v);
    }
    if (core >= 0 || m == n) break;
    m = std::min<long>(n, 2 * m);
  }
  if (core < 0) {  // the whole mesh is too small a component for the share: take its largest part
    for (long i = 0; i < added; ++i) {
      const int r = find(order[static_cast<std::size_t>(i)]);
      if (core < 0 || s.area[r] > s.area[core]) core = r;
    }
  }
  // The occurrences: the core, then every comparably large region at the core's level.
  std::vector<int> roots{core};
  for (long i = 0; i < added; ++i) {
    const int v = order[static_cast<std::size_t>(i)];
    if (s.parent[v] == v && v != core && s.area[v] >= o.instance_fraction * need) roots.push_back(v);
  }
  std::vector<std::vector<int>> groups(roots.size());
  std::vector<double> group_area(roots.size(), 0.0);
  for (long i = 0; i < added; ++i) {
    const int v = order[static_cast<std::size_t>(i)];
    const int r = find(v);
    const auto it = std::find(roots.begin(), roots.end(), r);
    if (it == roots.end()) continue;
    const std::size_t g = static_cast<std::size_t>(it - roots.begin());
    groups[g].push_back(v);
    group_area[g] += p.areas[vertex_of[v]];
  }
  for (std::size_t g = 0; g < groups.size(); ++g) {
    for (int v : groups[g]) s.group_of[v] = static_cast<int>(g);
  }
  // Grow each further occurrence to the needed area through its lowest-q neighbours (ties by
  // vertex index, as the vertex order gives them).
  for (std::size_t g = 1; g < groups.size(); ++g) {
    using Item = std::pair<float, int>;  // q, vertex index
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> frontier;
    auto push_neighbours = [&](int v) {
      for (int k = p.adjacency_offset[v]; k < p.adjacency_offset[v + 1]; ++k) {
        const int w = p.adjacency[k];
        if (s.group_of[w] >= 0) continue;
        ensure_q(w);
        frontier.emplace(q[w], vertex_of[w]);
      }
    };
    for (int v : groups[g]) push_neighbours(v);
    while (group_area[g] < need && !frontier.empty()) {
      const int v = p.vertex_slot[frontier.top().second];
      frontier.pop();
      if (s.group_of[v] >= 0) continue;
      s.group_of[v] = static_cast<int>(g);
      groups[g].push_back(v);
      group_area[g] += p.areas[vertex_of[v]];
      push_neighbours(v);
    }
  }
  // Back to the defaults where this sweep wrote.
  for (const int v : order) {
    s.parent[v] = -1;
    s.area[v] = 0.0;
  }
  for (const auto& g : groups) {
    for (int v : g) s.group_of[v] = -1;
  }
  for (long c : computed) {
    s.block_done[static_cast<std::size_t>(c)] = 0;
    const long b = c * kBlock;
    std::memset(s.known.data() + b, 0, static_cast<std::size_t>(std::min(kBlock, n - b)));
  }
  for (int v : singles) s.known[static_cast<std::size_t>(v)] = 0;
  for (auto& g : groups) {
    for (int& v : g) v = vertex_of[v];
    std::sort(g.begin(), g.end());
  }
  return groups;
}

// One mesh's answer. `on_label(v, l)`: vertex v lies on label l (d_l = 0).
MeshResult view_result(const MeshView& p, const Ellipsoid& e, const Painted& painted, const AnswerOptions& options,
                       bool with_regions, AbsentLabel absent) {
  MeshResult r;
  r.entry = p.entry;
  r.vertex_count = static_cast<int>(p.n);
  ScanTerms t = scan_terms(p, e, absent);
  std::vector<std::vector<int>> groups;
  if (options.extent == Extent::Share) {
    if (t.dims.empty() || !view_has_meaning(p, painted)) {
      r.rejected = true;
      return r;
    }
    cap_scan_axes(t, options.axis_cap);
    if (painted.whole_labels) {
      // Whole parts painted ask for those parts: each mesh answers with its own vertices of the
      // same labels (d_l = 0), whatever their share of it (a pig's legs are shorter than a cow's).
      std::vector<int> own;
      for (int v = 0; v < static_cast<int>(p.n); ++v) {
        for (int l : painted.whole) {
          const float* col = l < static_cast<int>(p.column.size()) ? p.column[static_cast<std::size_t>(l)] : nullptr;
          if (col && col[p.vertex_slot[v]] <= 0.0f) {
            own.push_back(v);
            break;
          }
        }
      }
      groups = view_regions(p, own);
    } else {
      groups = view_sized(p, t, painted, options, options.prune);
    }
    for (const auto& g : groups) r.selected.insert(r.selected.end(), g.begin(), g.end());
    std::sort(r.selected.begin(), r.selected.end());
  } else {
    if (!view_may_intersect(p, t)) {
      r.rejected = true;
      return r;
    }
    r.selected = view_inside(p, t, options.prune);
    if (!with_regions) return r;
    groups = view_regions(p, r.selected);
  }
  if (!with_regions) return r;
  for (auto& verts : groups) {
    Region region;
    for (int v : verts) {
      region.area += p.areas[v];
      region.mean_q += view_q(p, t, v);
    }
    region.mean_q /= static_cast<double>(verts.size());
    region.vertices = std::move(verts);
    r.regions.push_back(std::move(region));
  }
  std::sort(r.regions.begin(), r.regions.end(), [](const Region& a, const Region& b) { return a.area > b.area; });
  return r;
}

}  // namespace graft::select::view_scan
