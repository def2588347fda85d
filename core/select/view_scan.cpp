// The scan of one mesh's prepared arrays (MeshView) by an ellipsoid: q per vertex, cluster bounds
// that prune, the vertices inside, the sized sweep, and the connected regions of an answer.
#include "core/select/view_scan.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>
#if defined(__GLIBC__)
#include <malloc.h>
#endif
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <functional>
#include <limits>
#include <memory>
#include <queue>
#include <thread>
#include <utility>
#include "core/mesh/topology.hpp"
#include "core/select/landmarks.hpp"
#include "core/util/error.hpp"

namespace graft::select::view_scan {

ScanTerms scan_terms(const MeshView& p, const Ellipsoid& e, AbsentLabel absent) {
  ScanTerms t;
  t.dims.reserve(static_cast<std::size_t>(e.dims()));
  t.center.reserve(static_cast<std::size_t>(e.dims()));
  t.inv2.reserve(static_cast<std::size_t>(e.dims()));
  for (int i = 0; i < e.dims(); ++i) {
    if (!std::isfinite(e.axes[i])) continue;
    if (!p.present[i] && absent == AbsentLabel::Skip) continue;
    t.dims.push_back(i);
    t.center.push_back(static_cast<float>(e.center[i]));
    t.inv2.push_back(static_cast<float>(1.0 / (e.axes[i] * e.axes[i])));
  }
  return t;
}

void add_placement(const MeshView& p, ScanTerms& t, const Painted& painted, const AnswerOptions& o) {
  if (!(o.placement_weight > 0.0) || !painted.placement.valid || !p.frame || !p.position[0] || !p.position_lo[0])
    return;
  const std::vector<Eigen::Vector3d> at = map_placement(painted.placement, *p.frame, o.placement_from);
  if (at.empty()) return;
  const double s2 = painted.placement.radius * painted.placement.radius + o.placement_floor * o.placement_floor;
  t.place_weight = static_cast<float>(o.placement_weight / std::max(s2, 1e-300));
  t.place_cap2 = o.placement_cap > 0.0 ? static_cast<float>(o.placement_cap * o.placement_cap)
                                       : std::numeric_limits<float>::infinity();
  for (const Eigen::Vector3d& c : at) {
    for (int i = 0; i < 3; ++i) t.places.push_back(static_cast<float>(c[i]));
  }
  // Each block's bound: the squared distance from the nearest place to the block's box, in
  // double (at most the float distance of any of its slots but for the float's rounding, which
  // the floors' relative margin covers).
  const long blocks = (p.n + semantic::kStoreClusterSize - 1) / semantic::kStoreClusterSize;
  t.extra_floor.assign(static_cast<std::size_t>(blocks), 0.0);
  const double w = t.place_weight, cap2 = t.place_cap2;
  for (long b = 0; b < blocks; ++b) {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t c = 0; c + 2 < t.places.size(); c += 3) {
      double d2 = 0.0;
      for (int i = 0; i < 3; ++i) {
        const double x = t.places[c + static_cast<std::size_t>(i)];
        const double d =
            std::clamp(x, static_cast<double>(p.position_lo[i][b]), static_cast<double>(p.position_hi[i][b])) - x;
        d2 += d * d;
      }
      best = std::min(best, d2);
    }
    t.extra_floor[static_cast<std::size_t>(b)] = w * std::min(best, cap2);
  }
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

double view_q(const MeshView& p, const ScanTerms& t, int v) { return view_slot_q(p, t, p.vertex_slot[v]); }

double view_slot_q(const MeshView& p, const ScanTerms& t, int slot) {
  double q = 0.0;
  for (std::size_t k = 0; k < t.dims.size(); ++k) {
    const float* col = p.column[static_cast<std::size_t>(t.dims[k])];
    const double d = static_cast<double>(col ? col[slot] : p.far) - t.center[k];
    q += d * d * t.inv2[k];
  }
  q += placement_term(p, t, slot);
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
  if (!t.extra_floor.empty()) q += t.extra_floor[static_cast<std::size_t>(c)];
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
  if (!t.places.empty()) {
    for (long j = 0; j < len; ++j) q[j] += placement_term(p, t, b + j);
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
  q += placement_term(p, t, slot);
  return q;
}

// The slots (rows) of the vertices inside, in no particular order. Blocks of rows (one block per
// cluster): each block's q lives in L1 while the scanned columns stream through it once; blocks
// whose bounds keep them outside are not read (with `prune`); large meshes split them over threads.
std::vector<int> view_inside_slots(const MeshView& p, const ScanTerms& t, bool prune) {
  constexpr long kBlock = semantic::kStoreClusterSize;
  constexpr long kChunk = 16384;  // rows per parallel task (a whole number of blocks)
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
      for (long j = 0; j < len; ++j) {
        if (q[j] < 1.0f) out.push_back(static_cast<int>(b + j));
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
  return out;
}

std::vector<int> view_inside(const MeshView& p, const ScanTerms& t, bool prune) {
  std::vector<int> out = view_inside_slots(p, t, prune);
  for (int& k : out) k = p.cluster_vertices[k];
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

// Per-thread marks by slot for the answer's connected regions, kept at -2 between meshes (reset
// where written), so that a mesh costs what its answer touches rather than an array of its size.
std::vector<int>& region_marks(long n) {
  thread_local std::vector<int> marks;  // by slot; -2: not in the set
  if (static_cast<long>(marks.size()) < n) marks.resize(static_cast<std::size_t>(n), -2);
  return marks;
}

// Per-thread arrays of the sweep, by slot, kept between meshes at their defaults (parent -1, area
// 0, no group, no block computed) and reset only where a sweep touched them, so that a mesh costs
// what its answer touches, not its size; and the per-mesh lists, cleared but kept allocated.
struct SweepScratch {
  std::vector<int> parent, group_of;
  std::vector<double> area;
  std::vector<float> q;
  std::vector<char> known;  // q[v] computed
  std::vector<char> block_done;
  // A computed slot not yet taken: its q's bits above its vertex index (q >= 0, so the bits order
  // as the floats do, and the keys order as the full scan does: q, then vertex index).
  struct Item {
    std::uint64_t key;
    int slot;
  };
  std::vector<Item> pool;
  std::vector<std::uint64_t> pool_keys;  // the pool's keys alone while blocks join (a loop the compiler vectorizes)
  std::vector<std::pair<std::uint64_t, int>> frontier;  // a min-heap: key, slot
  std::vector<std::uint64_t> members;                   // a group's vertex index above its slot, to sort
  // The occurrences by slot while they grow (only the first `groups` are this mesh's), their
  // roots and areas.
  std::vector<std::vector<int>> groups;
  std::vector<int> roots;
  std::vector<double> group_area;
  std::vector<std::pair<double, int>> floors;  // a min-heap of the blocks not computed: bound, block
  std::vector<double> floor_of;                // by block
  std::vector<int> order, computed, singles;
  void reserve(long n, long blocks) {
    if (static_cast<long>(parent.size()) < n) {
      parent.resize(static_cast<std::size_t>(n), -1);
      group_of.resize(static_cast<std::size_t>(n), -1);
      area.resize(static_cast<std::size_t>(n), 0.0);
      q.resize(static_cast<std::size_t>(n), 0.0f);
      known.resize(static_cast<std::size_t>(n), 0);
    }
    if (static_cast<long>(block_done.size()) < blocks) block_done.resize(static_cast<std::size_t>(blocks), 0);
    pool.clear();
    pool_keys.clear();
    floors.clear();
    order.clear();
    computed.clear();
    singles.clear();
  }
};

SweepScratch& sweep_scratch() {
  thread_local SweepScratch s;
  return s;
}

// `v` with room for `n` elements, its pages written once (the first write to a page is a fault,
// about 20 us in this virtual machine), and empty.
template <class T>
void scan_touch_capacity(std::vector<T>& v, std::size_t n) {
  v.reserve(n);
  v.resize(n);
  v.clear();
}

// This thread's scratch sized for meshes of up to `n` vertices, every array written once, and
// `heap_bytes` of this thread's malloc arena written and freed (kept by malloc: prepare_threads).
void scan_prepare_this_thread(long n, std::size_t heap_bytes) {
  region_marks(n);
  SweepScratch& s = sweep_scratch();
  const long blocks = (n + semantic::kStoreClusterSize - 1) / semantic::kStoreClusterSize;
  s.reserve(n, blocks);
  const auto un = static_cast<std::size_t>(n);
  scan_touch_capacity(s.pool, un);
  scan_touch_capacity(s.pool_keys, un);
  scan_touch_capacity(s.frontier, un);
  scan_touch_capacity(s.members, un);
  scan_touch_capacity(s.order, un);
  scan_touch_capacity(s.singles, un);
  scan_touch_capacity(s.computed, static_cast<std::size_t>(blocks));
  scan_touch_capacity(s.floors, static_cast<std::size_t>(blocks));
  scan_touch_capacity(s.floor_of, static_cast<std::size_t>(blocks));
  // The occurrences: the core and a second one (both hands) each as large as a mesh.
  constexpr std::size_t kGroups = 2;
  if (s.groups.size() < kGroups) s.groups.resize(kGroups);
  for (auto& g : s.groups) scan_touch_capacity(g, un);
  // Pieces well below the mmap threshold, so that they come from the arena and, freed, join its
  // top (which malloc keeps once the trim threshold is above it).
  constexpr std::size_t kPiece = 32u << 10;
  std::vector<std::unique_ptr<char[]>> pieces;
  pieces.reserve(heap_bytes / kPiece + 1);
  for (std::size_t done = 0; done < heap_bytes; done += kPiece) {
    pieces.emplace_back(new char[kPiece]);
    std::memset(pieces.back().get(), 0, kPiece);
  }
}

inline std::uint64_t sweep_key(float q, int vertex) {
  std::uint32_t bits = 0;
  std::memcpy(&bits, &q, sizeof bits);
  return (static_cast<std::uint64_t>(bits) << 32) | static_cast<std::uint32_t>(vertex);
}

// The keys below which a vertex's q is below `bound` (a block's floor): the bits of the largest
// float not above it, 0 when it is not positive (no q is below it).
std::uint64_t sweep_bound_key(double bound) {
  if (!(bound > 0.0)) return 0;
  float f = static_cast<float>(bound);
  if (static_cast<double>(f) > bound) f = std::nextafter(f, 0.0f);
  return sweep_key(f, 0);
}

// cluster_floor of every block into `out`, a dimension at a time over the blocks (the blocks'
// ranges are contiguous per dimension), with the same double operations, so the same bounds.
void block_floors(const MeshView& p, const ScanTerms& t, long blocks, std::vector<double>& out) {
  out.assign(static_cast<std::size_t>(blocks), 0.0);
  for (std::size_t k = 0; k < t.dims.size(); ++k) {
    const std::size_t i = static_cast<std::size_t>(t.dims[k]);
    const double c = t.center[k], w = t.inv2[k];
    const float* lo = p.cluster_lo[i];
    const float* hi = p.cluster_hi[i];
    for (long b = 0; b < blocks; ++b) {
      const double l = lo ? lo[b] : p.far, h = hi ? hi[b] : p.far;
      const double d = std::clamp(c, l, h) - c;
      out[static_cast<std::size_t>(b)] += d * d * w;
    }
  }
  for (std::size_t b = 0; b < t.extra_floor.size() && b < out.size(); ++b) out[b] += t.extra_floor[b];
  for (double& q : out) q = q * (1.0 - 1e-4) - 1e-30;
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
//
// Everything is by slot (a block's slots are consecutive, and so are their values, areas and
// neighbour lists); the vertex index of slot k is p.cluster_vertices[k], used to break ties in q
// as the vertex order does, and for the answer.
class SizedSweep {
 public:
  SizedSweep(const MeshView& p, const ScanTerms& t, const Painted& painted, const AnswerOptions& o)
      : p_(p), t_(t), painted_(painted), o_(o), s_(sweep_scratch()), n_(p.n), blocks_((p.n + kBlock - 1) / kBlock) {
    s_.reserve(n_, blocks_);
    q_ = s_.q.data();
    keep_ = o.keep_to_labels && !painted.labels.empty();
  }
  SizedSweep(const SizedSweep&) = delete;
  SizedSweep& operator=(const SizedSweep&) = delete;
  ~SizedSweep() { reset(); }

  SizedGroups run(bool prune) {
    const double need = std::clamp(painted_.share * o_.scale / std::max(painted_.pieces, 1), 0.0, 1.0) * p_.total_area;
    if (prune) {
      block_floors(p_, t_, blocks_, s_.floor_of);
      for (long c = 0; c < blocks_; ++c) s_.floors.emplace_back(s_.floor_of[static_cast<std::size_t>(c)], c);
      std::make_heap(s_.floors.begin(), s_.floors.end(), std::greater<>());
    } else {
      for (long c = 0; c < blocks_; ++c) add_block(c);
    }
    const int core = sweep(need);
    return occurrences(core, need);
  }

 private:
  static constexpr long kBlock = semantic::kStoreClusterSize;

  // keep_to_labels: a vertex off every painted label is taken last.
  bool off_labels(int k) const {
    for (int l : painted_.labels) {
      const float* col = l < static_cast<int>(p_.column.size()) ? p_.column[static_cast<std::size_t>(l)] : nullptr;
      if (col && col[k] <= 0.0f) return false;
    }
    return true;
  }
  // Computes block c's q and puts its slots in the pool (once).
  void add_block(long c) {
    if (s_.block_done[static_cast<std::size_t>(c)]) return;
    s_.block_done[static_cast<std::size_t>(c)] = 1;
    s_.computed.push_back(static_cast<int>(c));
    const long b = c * kBlock, len = std::min(kBlock, n_ - b);
    // The sweep reads the block's areas and neighbour lists later: fetched now, they arrive while
    // the other blocks are computed and the pool is sorted.
    for (long k = b; k < b + len; k += 8) __builtin_prefetch(p_.areas + k);
    for (long k = b; k < b + len; k += 16) {
      __builtin_prefetch(p_.adjacency_offset + k);
      __builtin_prefetch(p_.cluster_vertices + k);
    }
    block_q(p_, t_, b, len, q_ + b);
    std::memset(s_.known.data() + b, 1, static_cast<std::size_t>(len));
    for (long k = b; k < b + len; ++k) {
      if (keep_ && off_labels(static_cast<int>(k))) q_[k] = std::numeric_limits<float>::infinity();
      const std::uint64_t key = sweep_key(q_[k], p_.cluster_vertices[k]);
      s_.pool.push_back({key, static_cast<int>(k)});
      s_.pool_keys.push_back(key);
    }
    __builtin_prefetch(p_.adjacency + p_.adjacency_offset[b]);
  }
  void ensure_q(int k) {
    if (s_.known[static_cast<std::size_t>(k)]) return;
    s_.known[static_cast<std::size_t>(k)] = 1;
    s_.singles.push_back(k);
    q_[k] = keep_ && off_labels(k) ? std::numeric_limits<float>::infinity() : slot_q(p_, t_, k);
  }
  // Blocks join, lowest bound first, until `want` of the pool are below every block left (then
  // they are the `want` lowest of the mesh); those move from the pool to `order`, lowest first.
  void take(std::size_t want) {
    auto& pool = s_.pool;
    while (!s_.floors.empty()) {
      if (pool.size() >= want) {
        const std::uint64_t bound = sweep_bound_key(s_.floors.front().first);
        std::size_t below = 0;
        for (const std::uint64_t key : s_.pool_keys) below += key < bound ? 1 : 0;
        if (below >= want) break;
      }
      std::pop_heap(s_.floors.begin(), s_.floors.end(), std::greater<>());
      const long c = s_.floors.back().second;
      s_.floors.pop_back();
      add_block(c);
    }
    auto by_key = [](const SweepScratch::Item& a, const SweepScratch::Item& b) { return a.key < b.key; };
    std::nth_element(pool.begin(), pool.begin() + static_cast<long>(want - 1), pool.end(), by_key);
    std::sort(pool.begin(), pool.begin() + static_cast<long>(want), by_key);
    for (std::size_t i = 0; i < want; ++i) s_.order.push_back(pool[i].slot);
    pool.erase(pool.begin(), pool.begin() + static_cast<long>(want));
    s_.pool_keys.clear();
    for (const auto& item : pool) s_.pool_keys.push_back(item.key);
  }
  int find(int v) {
    while (s_.parent[v] != v) {
      s_.parent[v] = s_.parent[s_.parent[v]];
      v = s_.parent[v];
    }
    return v;
  }
  // Takes the lowest-q vertices into the union-find until a region covers `need`: its root (or,
  // when the whole mesh is too small a component for the share, the root of its largest part).
  int sweep(double need) {
    // Only the lowest-q vertices take part: a count for about one and a half times the needed
    // area, doubled until the sweep completes. The vertices are taken in the same order whatever
    // the batches, so the count changes the cost only: a compact core completes within the first
    // batch, and every vertex counted beyond it is computed, selected and sorted for nothing.
    long m = std::min<long>(n_, static_cast<long>(1.5 * n_ * need / std::max(p_.total_area, 1e-300)) + 64);
    int core = -1;
    const auto& order = s_.order;
    while (core < 0) {
      take(static_cast<std::size_t>(m) - order.size());
      for (; added_ < m && core < 0; ++added_) {
        // The vertices come in order of q, and the sweep waits on memory for each one's area and
        // neighbours. Fetch them a few vertices ahead: the same work, overlapped.
        constexpr long kAhead = 16;
        if (added_ + kAhead < static_cast<long>(order.size())) {
          const int u = order[static_cast<std::size_t>(added_ + kAhead)];
          __builtin_prefetch(p_.areas + u);
          __builtin_prefetch(p_.adjacency_offset + u);
        }
        if (added_ + kAhead / 2 < static_cast<long>(order.size())) {
          const int u = order[static_cast<std::size_t>(added_ + kAhead / 2)];
          __builtin_prefetch(p_.adjacency + p_.adjacency_offset[u]);
        }
        const int v = order[static_cast<std::size_t>(added_)];
        s_.parent[v] = v;
        s_.area[v] = p_.areas[v];
        for (int k = p_.adjacency_offset[v]; k < p_.adjacency_offset[v + 1]; ++k) {
          const int w = p_.adjacency[k];
          if (s_.parent[w] < 0) continue;
          const int a = find(v), b = find(w);
          if (a == b) continue;
          s_.parent[a] = b;
          s_.area[b] += s_.area[a];
        }
        if (s_.area[find(v)] >= need) core = find(v);
      }
      if (core >= 0 || m == n_) break;
      m = std::min<long>(n_, 2 * m);
    }
    if (core < 0) {
      for (long i = 0; i < added_; ++i) {
        const int r = find(order[static_cast<std::size_t>(i)]);
        if (core < 0 || s_.area[r] > s_.area[core]) core = r;
      }
    }
    return core;
  }
  // The core, then every comparably large region at the core's level, each further one grown to
  // the needed area through its lowest-q neighbours (ties by vertex index, as the vertex order
  // gives them); as vertex indices, sorted.
  SizedGroups occurrences(int core, double need) {
    const auto& order = s_.order;
    auto& roots = s_.roots;
    roots.assign(1, core);
    for (long i = 0; i < added_; ++i) {
      const int v = order[static_cast<std::size_t>(i)];
      if (s_.parent[v] == v && v != core && s_.area[v] >= o_.instance_fraction * need) roots.push_back(v);
    }
    if (s_.groups.size() < roots.size()) s_.groups.resize(roots.size());
    groups_ = roots.size();
    for (std::size_t g = 0; g < groups_; ++g) s_.groups[g].clear();
    auto& groups = s_.groups;
    auto& group_area = s_.group_area;
    group_area.assign(roots.size(), 0.0);
    for (long i = 0; i < added_; ++i) {
      const int v = order[static_cast<std::size_t>(i)];
      const auto it = std::find(roots.begin(), roots.end(), find(v));
      if (it == roots.end()) continue;
      const std::size_t g = static_cast<std::size_t>(it - roots.begin());
      groups[g].push_back(v);
      group_area[g] += p_.areas[v];
    }
    for (std::size_t g = 0; g < groups_; ++g) {
      for (int v : groups[g]) s_.group_of[v] = static_cast<int>(g);
    }
    auto& frontier = s_.frontier;  // keys order as (q, vertex index) do
    for (std::size_t g = 1; g < groups_; ++g) {
      frontier.clear();
      auto push_neighbours = [&](int v) {
        for (int k = p_.adjacency_offset[v]; k < p_.adjacency_offset[v + 1]; ++k) {
          const int w = p_.adjacency[k];
          if (s_.group_of[w] >= 0) continue;
          ensure_q(w);
          frontier.emplace_back(sweep_key(q_[w], p_.cluster_vertices[w]), w);
          std::push_heap(frontier.begin(), frontier.end(), std::greater<>());
        }
      };
      for (int v : groups[g]) push_neighbours(v);
      while (group_area[g] < need && !frontier.empty()) {
        std::pop_heap(frontier.begin(), frontier.end(), std::greater<>());
        const int v = frontier.back().second;
        frontier.pop_back();
        if (s_.group_of[v] >= 0) continue;
        s_.group_of[v] = static_cast<int>(g);
        groups[g].push_back(v);
        group_area[g] += p_.areas[v];
        push_neighbours(v);
      }
    }
    reset();
    // Each group by vertex index, with its slots in the same order (the regions' areas and q).
    SizedGroups out;
    out.vertices.resize(groups_);
    out.slots = &s_.groups;
    for (std::size_t g = 0; g < groups_; ++g) {
      auto& keys = s_.members;
      keys.clear();
      for (int v : groups[g])
        keys.push_back((static_cast<std::uint64_t>(p_.cluster_vertices[v]) << 32) | static_cast<std::uint32_t>(v));
      std::sort(keys.begin(), keys.end());
      std::vector<int>& vertices = out.vertices[g];
      std::vector<int>& slots = s_.groups[g];
      vertices.resize(keys.size());
      for (std::size_t i = 0; i < keys.size(); ++i) {
        vertices[i] = static_cast<int>(keys[i] >> 32);
        slots[i] = static_cast<int>(keys[i] & 0xffffffffu);
      }
    }
    return out;
  }
  // Back to the defaults where this sweep wrote (once).
  void reset() {
    if (reset_) return;
    reset_ = true;
    for (const int v : s_.order) {
      s_.parent[v] = -1;
      s_.area[v] = 0.0;
    }
    for (std::size_t g = 0; g < groups_; ++g) {
      for (int v : s_.groups[g]) s_.group_of[v] = -1;
    }
    for (int c : s_.computed) {
      s_.block_done[static_cast<std::size_t>(c)] = 0;
      const long b = c * kBlock;
      std::memset(s_.known.data() + b, 0, static_cast<std::size_t>(std::min(kBlock, n_ - b)));
    }
    for (int v : s_.singles) s_.known[static_cast<std::size_t>(v)] = 0;
  }

  const MeshView& p_;
  const ScanTerms& t_;
  const Painted& painted_;
  const AnswerOptions& o_;
  SweepScratch& s_;
  const long n_, blocks_;
  float* q_ = nullptr;
  bool keep_ = false;
  long added_ = 0;          // of s_.order, joined the union-find
  std::size_t groups_ = 0;  // occurrences in s_.groups
  bool reset_ = false;
};

void prepare_threads(long largest, std::size_t answer_bytes) {
#if defined(__GLIBC__)
  // Freed memory stays with malloc (up to 64 MB at an arena's top) instead of going back to the
  // kernel, and blocks up to 8 MB come from the arenas (a database's answer list is a few hundred
  // kB, which glibc would map afresh): what was written once here is not faulted in again.
  mallopt(M_TRIM_THRESHOLD, 64 << 20);
  mallopt(M_MMAP_THRESHOLD, 8 << 20);
#endif
  const int threads = std::max(1, tbb::this_task_arena::max_concurrency());
  const std::size_t heap_bytes = answer_bytes / static_cast<std::size_t>(threads);
  // One task per thread: each waits (a bounded time) until every thread has taken one, so that
  // none takes two and every thread's scratch is prepared, and the workers are started.
  std::atomic<int> arrived{0};
  tbb::parallel_for(
      tbb::blocked_range<int>(0, threads, 1),
      [&](const tbb::blocked_range<int>& r) {
        for (int i = r.begin(); i != r.end(); ++i) {
          scan_prepare_this_thread(largest, heap_bytes);
          arrived.fetch_add(1);
          const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(200);
          while (arrived.load() < threads && std::chrono::steady_clock::now() < until) std::this_thread::yield();
        }
      },
      tbb::simple_partitioner());
}

SizedGroups view_sized_groups(const MeshView& p, const ScanTerms& t, const Painted& painted, const AnswerOptions& o,
                              bool prune) {
  if (p.n == 0) return {};
  SizedSweep sweep(p, t, painted, o);
  return sweep.run(prune);
}

std::vector<std::vector<int>> view_sized(const MeshView& p, const ScanTerms& t, const Painted& painted,
                                         const AnswerOptions& o, bool prune) {
  return view_sized_groups(p, t, painted, o, prune).vertices;
}

// The slots of the vertices on any of `labels` (d_l = 0), in slot order. Slot by slot, a cluster at a time; with
// `prune`, a cluster whose range starts above 0 on each of them has none (the ranges are the
// exact minima of the floats compared here, so nothing is missed).
std::vector<int> view_on_labels(const MeshView& p, const std::vector<int>& labels, bool prune) {
  std::vector<const float*> cols, lows;
  for (int l : labels) {
    if (l < 0 || l >= static_cast<int>(p.column.size()) || !p.column[static_cast<std::size_t>(l)]) continue;
    cols.push_back(p.column[static_cast<std::size_t>(l)]);
    lows.push_back(p.cluster_lo[static_cast<std::size_t>(l)]);
  }
  std::vector<int> own;
  constexpr long kBlock = semantic::kStoreClusterSize;
  for (long c = 0; c < p.clusters; ++c) {
    if (prune) {
      bool reaches = false;
      for (const float* lo : lows) reaches = reaches || lo[c] <= 0.0f;
      if (!reaches) continue;
    }
    for (long k = c * kBlock; k < std::min(p.n, (c + 1) * kBlock); ++k) {
      for (const float* col : cols) {
        if (col[k] <= 0.0f) {
          own.push_back(static_cast<int>(k));
          break;
        }
      }
    }
  }
  return own;
}

// The answer made of the vertices at `slots` (a set): `selected` sorted, and with `with_regions`
// their connected regions as connected_regions gives them (the mesh's vv order; numbered by their
// least vertex), each region's area and mean q summed over its vertices in vertex order, the
// largest region first. Walked by slot, so that no vertex's slot is looked up (a cache miss
// each), and one sort of the answer orders every region too.
void answer_of_slots(const MeshView& p, const ScanTerms& t, const std::vector<int>& slots, bool with_regions,
                     MeshResult& r) {
  thread_local std::vector<std::uint64_t> keys;  // vertex index above slot: sorted, vertex order
  thread_local std::vector<int> stack, sizes;
  keys.clear();
  for (int k : slots)
    keys.push_back((static_cast<std::uint64_t>(p.cluster_vertices[k]) << 32) | static_cast<std::uint32_t>(k));
  std::sort(keys.begin(), keys.end());
  r.selected.resize(keys.size());
  for (std::size_t i = 0; i < keys.size(); ++i) r.selected[i] = static_cast<int>(keys[i] >> 32);
  if (!with_regions) return;
  // The regions numbered in order of their least vertex (the sorted keys' order).
  std::vector<int>& mark = region_marks(p.n);  // -1: in the set, not yet in a region
  for (int k : slots) mark[static_cast<std::size_t>(k)] = -1;
  sizes.clear();
  for (const std::uint64_t key : keys) {
    const int start = static_cast<int>(key & 0xffffffffu);
    if (mark[static_cast<std::size_t>(start)] != -1) continue;
    const int id = static_cast<int>(sizes.size());
    sizes.push_back(0);
    mark[static_cast<std::size_t>(start)] = id;
    stack.push_back(start);
    while (!stack.empty()) {
      const int v = stack.back();
      stack.pop_back();
      ++sizes[static_cast<std::size_t>(id)];
      for (int k = p.adjacency_offset[v]; k < p.adjacency_offset[v + 1]; ++k) {
        const int w = p.adjacency[k];
        if (mark[static_cast<std::size_t>(w)] == -1) {
          mark[static_cast<std::size_t>(w)] = id;
          stack.push_back(w);
        }
      }
    }
  }
  r.regions.resize(sizes.size());
  for (std::size_t g = 0; g < sizes.size(); ++g) r.regions[g].vertices.reserve(static_cast<std::size_t>(sizes[g]));
  for (const std::uint64_t key : keys) {
    const int slot = static_cast<int>(key & 0xffffffffu);
    Region& region = r.regions[static_cast<std::size_t>(mark[static_cast<std::size_t>(slot)])];
    region.vertices.push_back(static_cast<int>(key >> 32));
    region.area += p.areas[slot];
    region.mean_q += view_slot_q(p, t, slot);
  }
  for (int k : slots) mark[static_cast<std::size_t>(k)] = -2;
  for (Region& region : r.regions) region.mean_q /= static_cast<double>(region.vertices.size());
  std::sort(r.regions.begin(), r.regions.end(), [](const Region& a, const Region& b) { return a.area > b.area; });
}

// One mesh's answer. `on_label(v, l)`: vertex v lies on label l (d_l = 0).
MeshResult view_result(const MeshView& p, const Ellipsoid& e, const Painted& painted, const AnswerOptions& options,
                       bool with_regions, AbsentLabel absent) {
  MeshResult r;
  r.entry = p.entry;
  r.vertex_count = static_cast<int>(p.n);
  if (options.extent == Extent::Share && !view_has_meaning(p, painted)) {
    r.rejected = true;
    return r;
  }
  ScanTerms t = scan_terms(p, e, absent);
  SizedGroups groups;  // slots empty: the regions look their vertices' slots up
  if (options.extent == Extent::Share) {
    if (t.dims.empty()) {
      r.rejected = true;
      return r;
    }
    cap_scan_axes(t, options.axis_cap);
    if (painted.whole_labels) {
      // Whole parts painted ask for those parts: each mesh answers with its own vertices of the
      // same labels (d_l = 0), whatever their share of it (a pig's legs are shorter than a cow's).
      answer_of_slots(p, t, view_on_labels(p, painted.whole, options.prune), with_regions, r);
      return r;
    }
    add_placement(p, t, painted, options);
    r.placement = !t.places.empty();
    groups = view_sized_groups(p, t, painted, options, options.prune);
    // The groups are sorted and disjoint: merged, not sorted again.
    std::size_t total = 0;
    for (const auto& g : groups.vertices) total += g.size();
    r.selected.reserve(total);
    for (const auto& g : groups.vertices) {
      const auto middle = static_cast<long>(r.selected.size());
      r.selected.insert(r.selected.end(), g.begin(), g.end());
      if (middle > 0) std::inplace_merge(r.selected.begin(), r.selected.begin() + middle, r.selected.end());
    }
  } else {
    if (!view_may_intersect(p, t)) {
      r.rejected = true;
      return r;
    }
    answer_of_slots(p, t, view_inside_slots(p, t, options.prune), with_regions, r);
    return r;
  }
  if (!with_regions) return r;
  const double unplaced = t.places.empty() ? unplaced_rank_term(painted.placement, options.placement_weight,
                                                                options.placement_floor, options.placement_cap)
                                           : 0.0;
  r.regions.reserve(groups.vertices.size());
  for (std::size_t g = 0; g < groups.vertices.size(); ++g) {
    std::vector<int>& verts = groups.vertices[g];
    const std::vector<int>* slots = groups.slots ? &(*groups.slots)[g] : nullptr;
    Region region;
    for (std::size_t i = 0; i < verts.size(); ++i) {
      const int slot = slots ? (*slots)[i] : p.vertex_slot[verts[i]];
      region.area += p.areas[slot];
      region.mean_q += view_slot_q(p, t, slot);
    }
    region.mean_q = region.mean_q / static_cast<double>(verts.size()) + unplaced;
    region.vertices = std::move(verts);
    r.regions.push_back(std::move(region));
  }
  std::sort(r.regions.begin(), r.regions.end(), [](const Region& a, const Region& b) { return a.area > b.area; });
  return r;
}

}  // namespace graft::select::view_scan
