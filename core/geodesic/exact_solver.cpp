// Exact polyhedral geodesics by window propagation.
//
// No exact window-propagation solver (MMP, Surazhsky-Kirsanov, Chen-Han, ICH, VTP) is packaged
// in Debian 12; CGAL's Surface_mesh_shortest_path is, but it is several times too slow for a
// whole descriptor. So this is our own, in the Chen-Han / Xin-Wang (ICH) family, with MMP's
// window-against-window trimming:
//   - A window is an interval [b0, b1] of one edge, seen from an unfolded (pseudo-)source s at
//     distance sigma; it propagates into the face across that edge and splits into at most two
//     children on the face's other two edges.
//   - Every window carries real paths, so every distance it gives is an upper bound. A part of a
//     window where some other real path is strictly shorter can carry no shortest path, so it is
//     cut off: against the edge's end vertices A, B (the difference is monotone along the edge;
//     the cut solves a linear equation), against the face's third vertex C, and against every
//     window already propagated through the same edge into the same face (the difference of two
//     distance functions changes sign only at the roots of a quadratic). A window stays one
//     interval: a dominated middle part is kept, which costs time, never accuracy.
//   - Saddle vertices (angle sum >= 2 pi - 1e-6), boundary and non-manifold vertices, and sources
//     become pseudo-sources: geodesics may bend around them, so they emit full-edge windows.
//   - Windows are processed in order of their nearest point (Dijkstra-like). The order affects
//     speed only: every cut compares against real paths, so the shortest path to each point
//     always survives (up to ties, where an equally short path does).
// Many sources make this cheap: windows from the nearest source prune the others early.
#include <algorithm>
#include <cmath>
#include <limits>

#include "core/geodesic/geodesic.hpp"
#include "core/geodesic/mesh_topology.hpp"

namespace graft::geodesic {

namespace {
constexpr double kTwoPi = 6.283185307179586476925286766559;
thread_local long long t_window_count = 0;

inline double norm2(double x, double y) { return std::sqrt(x * x + y * y); }

// The x where sigma + |s - x| = dq + |q - x| (x on the edge line, s = (sx, sy)), strictly inside
// (lo, hi), ascending; returns how many (a superset of the true zeros: squaring twice adds some).
// With k = sigma - dq, alpha = 2 (sx - qx), beta = |q|^2 - |s|^2 - k^2 the zeros satisfy
// 2 k |s - x| = alpha x + beta, i.e. (4k^2 - alpha^2) x^2 - (8 k^2 sx + 2 alpha beta) x
// + 4 k^2 |s|^2 - beta^2 = 0, whose discriminant factors as
// 16 k^2 ((beta + alpha sx)^2 + sy^2 (alpha^2 - 4 k^2)): computed that way, a double root near
// k = 0 is not lost to cancellation.
int equal_distance_points(double sx, double sy, double qx, double qy, double k, double lo, double hi, double out[2]) {
  const double alpha = 2.0 * (sx - qx);
  const double beta = qx * qx + qy * qy - sx * sx - sy * sy - k * k;
  double r[2];
  int n = 0;
  if (k == 0.0) {
    if (alpha != 0.0) r[n++] = -beta / alpha;
  } else {
    const double a2 = 4.0 * k * k - alpha * alpha;
    const double a1 = -(8.0 * k * k * sx + 2.0 * alpha * beta);
    const double a0 = 4.0 * k * k * (sx * sx + sy * sy) - beta * beta;
    const double reduced = (beta + alpha * sx) * (beta + alpha * sx) + sy * sy * (alpha * alpha - 4.0 * k * k);
    if (reduced >= 0.0) {
      const double root = 4.0 * std::abs(k) * std::sqrt(reduced);
      const double q = -0.5 * (a1 + std::copysign(root, a1));
      if (a2 != 0.0) r[n++] = q / a2;
      if (q != 0.0) r[n++] = a0 / q;
    }
  }
  int m = 0;
  for (int i = 0; i < n; ++i)
    if (std::isfinite(r[i]) && r[i] > lo && r[i] < hi) out[m++] = r[i];
  if (m == 2 && out[0] > out[1]) std::swap(out[0], out[1]);
  return m;
}

struct Window {
  double key;     // sigma + the distance from s to the nearest point of [b0, b1]
  double b0, b1;  // the interval, as distances from the edge's start vertex
  double sx, sy;  // the unfolded source in the edge frame (start at 0, end at (len, 0)); sy <= 0
  double sigma;   // the source's own distance
  int code;       // 3f + k: propagate into face f across its local edge k; -1 - v: vertex event
};

// Drops from w the parts of [lo, hi] (inside w) where a path of length dq + |q - x| (q a point in
// w's edge frame) is shorter than w's sigma + |s - x|; w stays one interval (the hull of what is
// kept). With `ties`, a window that equals the other everywhere on [lo, hi] counts as dominated
// (the other was propagated first). False when nothing is left.
bool trim_by_point(Window& w, double qx, double qy, double dq, double lo, double hi, double L, bool ties) {
  const double sx = w.sx, sy = w.sy;
  auto h = [&](double x) { return w.sigma + norm2(x - sx, sy) - dq - norm2(x - qx, qy); };
  const double hlo = h(lo), hhi = h(hi);
  const double tol = 1e-12 * (std::abs(w.sigma) + L + std::abs(sx) + std::abs(sy));
  if (hlo < -tol && hhi < -tol) {
    // Both ends better; the middle can still be worse, but only when the window would need to
    // split in two there, which this representation cannot do: keep it all.
    return true;
  }
  double r[2] = {0.0, 0.0};
  const int m = equal_distance_points(sx, sy, qx, qy, w.sigma - dq, lo, hi, r);
  double cuts[4] = {lo, r[0], r[1], hi};
  if (m < 2) cuts[m + 1] = hi;
  // Kept: [b0, lo) and (hi, b1] and the pieces of [lo, hi] where h <= 0.
  double keep0 = kInf, keep1 = -kInf;
  auto keep_outside = [&] {
    if (lo > w.b0) keep0 = w.b0, keep1 = std::max(keep1, lo);
    if (hi < w.b1) keep0 = std::min(keep0, hi), keep1 = w.b1;
  };
  keep_outside();
  bool all_tied = ties;
  for (int i = 0; i <= m; ++i) {
    const double hm = h(0.5 * (cuts[i] + cuts[i + 1]));
    if (std::abs(hm) > tol) all_tied = false;
    // A piece counts as dominated only if its ends agree (they are zeros, or lo / hi): a zero
    // lost to rounding then keeps the piece instead of dropping a part where w is shorter.
    const double guard = 1e-9 * (std::abs(w.sigma) + L + std::abs(sx) + std::abs(sy));
    if (hm <= 0.0 || h(cuts[i]) < -guard || h(cuts[i + 1]) < -guard) {
      keep0 = std::min(keep0, cuts[i]);
      keep1 = std::max(keep1, cuts[i + 1]);
    }
  }
  if (all_tied && std::abs(hlo) <= tol && std::abs(hhi) <= tol) {  // the same paths twice
    if (lo > w.b0 && hi < w.b1) return true;                       // covered in the middle only: keep it all
    keep0 = kInf;
    keep1 = -kInf;
    keep_outside();
  }
  if (lo > w.b0 && hi < w.b1 && keep0 == w.b0 && keep1 == w.b1) return true;
  if (!(keep1 - keep0 > 1e-12 * L)) return false;
  w.b0 = std::max(w.b0, keep0);
  w.b1 = std::min(w.b1, keep1);
  return true;
}
}  // namespace

struct ExactSolver::Impl {
  const Surface surface;
  detail::FaceAdjacency adjacency;
  std::vector<double> len;         // per face edge code: length of local edge k
  std::vector<double> cx, cy;      // per face edge code: third vertex in that edge's frame, cy >= 0
  std::vector<char> degenerate;    // per face: (near) zero area, windows do not cross it
  std::vector<char> pseudo;        // per vertex: may become a pseudo-source
  std::vector<int> corner_offset;  // per vertex: its corners (3f + c) in corners[...]
  std::vector<int> corners;

  explicit Impl(const Surface& s);
  std::vector<double> solve(const std::vector<int>& sources) const;
};

ExactSolver::Impl::Impl(const Surface& s) : surface(s) {
  detail::validate_faces(surface);
  adjacency = detail::build_face_adjacency(surface);
  const int nf = surface.num_faces(), n = surface.num_vertices();
  len.assign(3 * static_cast<std::size_t>(nf), 0.0);
  cx = cy = len;
  degenerate.assign(nf, 1);
  std::vector<double> angle_sum(n, 0.0);
  for (int f = 0; f < nf; ++f) {
    if (!adjacency.usable[f]) continue;
    const Tri& t = surface.faces[f];
    double l[3];
    for (int k = 0; k < 3; ++k)
      l[k] = len[3 * f + k] = (surface.vertices[t[(k + 1) % 3]] - surface.vertices[t[k]]).norm();
    const double lmax = std::max({l[0], l[1], l[2]});
    bool flat = !(lmax > 0.0);
    for (int k = 0; k < 3 && !flat; ++k) {
      const double a = l[k], b = l[(k + 1) % 3], c = l[(k + 2) % 3];  // edge k, then k+1, k+2
      // Third vertex (start of edge k+2) seen from edge k: |AC| = c, |BC| = b.
      const double x = (c * c - b * b + a * a) / (2.0 * a);
      const double y2 = c * c - x * x;
      cx[3 * f + k] = x;
      cy[3 * f + k] = y2 > 0.0 ? std::sqrt(y2) : 0.0;
      if (cy[3 * f + k] <= 1e-12 * lmax) flat = true;
    }
    if (flat) {
      for (int v : t) adjacency.boundary_vertex[v] = 1;
      continue;
    }
    degenerate[f] = 0;
    for (int c = 0; c < 3; ++c) {
      const double a = l[c], b = l[(c + 2) % 3], o = l[(c + 1) % 3];  // two edges at corner c, opposite
      const double cosine = std::clamp((a * a + b * b - o * o) / (2.0 * a * b), -1.0, 1.0);
      angle_sum[t[c]] += std::acos(cosine);
    }
  }
  pseudo.assign(n, 0);
  // Angle sums within 1e-6 of 2 pi count as saddles: a spare pseudo-source costs time, a missing
  // one would cost accuracy on nearly flat regions.
  for (int v = 0; v < n; ++v) pseudo[v] = adjacency.boundary_vertex[v] || angle_sum[v] >= kTwoPi - 1e-6;
  corner_offset.assign(n + 1, 0);
  for (int f = 0; f < nf; ++f)
    if (adjacency.usable[f])
      for (int v : surface.faces[f]) ++corner_offset[v + 1];
  for (int v = 0; v < n; ++v) corner_offset[v + 1] += corner_offset[v];
  corners.resize(corner_offset[n]);
  std::vector<int> fill(corner_offset.begin(), corner_offset.end() - 1);
  for (int f = 0; f < nf; ++f)
    if (adjacency.usable[f])
      for (int c = 0; c < 3; ++c) corners[fill[surface.faces[f][c]]++] = 3 * f + c;
}

// One loop over the window queue, its steps (relax, trim, emit) lambdas over the state they share:
// the window pool, the heap, the propagated windows and the distances. As separate functions
// they would take all of it as arguments, in the loop the descriptor spends its time in.
// NOLINTNEXTLINE(readability-function-size): see above.
std::vector<double> ExactSolver::Impl::solve(const std::vector<int>& sources) const {
  detail::validate_sources(sources, surface.num_vertices());
  std::vector<double> dist(surface.num_vertices(), kInf);
  // Windows live in a pool (recycled through a free list); the heap orders (key, slot) pairs.
  // Scratch reused across calls on the same thread (clear() keeps the capacity): fresh
  // allocations of this size cost more in page faults than the propagation itself.
  using Entry = std::pair<double, int>;
  thread_local std::vector<Window> pool;
  thread_local std::vector<int> free_slots;
  thread_local std::vector<Entry> heap;
  pool.clear();
  free_slots.clear();
  heap.clear();
  auto push = [&](const Window& w) {
    int slot;
    if (free_slots.empty()) {
      slot = static_cast<int>(pool.size());
      pool.push_back(w);
    } else {
      slot = free_slots.back();
      free_slots.pop_back();
      pool[slot] = w;
    }
    heap.emplace_back(w.key, slot);
    std::push_heap(heap.begin(), heap.end(), std::greater<Entry>());
  };
  // Per face edge code, the windows already propagated through it (a linked list in `done`).
  struct Done {
    Window w;
    int next;
  };
  thread_local std::vector<Done> done;
  thread_local std::vector<int> done_head;
  done.clear();
  done_head.assign(len.size(), -1);
  long long windows = 0;

  auto relax = [&](int v, double d) {
    if (d < dist[v]) {
      dist[v] = d;
      if (pseudo[v]) push({d, 0, 0, 0, 0, d, -1 - v});
    }
  };
  // Trims w against the distances of its edge's end vertices; false when nothing is left.
  auto trim = [&](Window& w) {
    const int f = w.code / 3, k = w.code % 3;
    const double L = len[w.code];
    const double dA = dist[surface.faces[f][k]], dB = dist[surface.faces[f][(k + 1) % 3]];
    auto r = [&](double x) { return norm2(x - w.sx, w.sy); };
    if (dB < kInf) {  // sigma + r(x) - dB - (L - x) is nondecreasing in x
      if (w.sigma + r(w.b0) > dB + (L - w.b0)) return false;
      if (w.sigma + r(w.b1) > dB + (L - w.b1)) {
        const double D = dB + L - w.sigma;
        const double x = (D * D - w.sx * w.sx - w.sy * w.sy) / (2.0 * (D - w.sx));
        if (std::isfinite(x)) w.b1 = std::clamp(x, w.b0, w.b1);
      }
    }
    if (dA < kInf) {  // sigma + r(x) - dA - x is nonincreasing in x
      if (w.sigma + r(w.b1) > dA + w.b1) return false;
      if (w.sigma + r(w.b0) > dA + w.b0) {
        const double E = dA - w.sigma;
        const double x = (w.sx * w.sx + w.sy * w.sy - E * E) / (2.0 * (E + w.sx));
        if (std::isfinite(x)) w.b0 = std::clamp(x, w.b0, w.b1);
      }
    }
    if (!(w.b1 - w.b0 > 1e-12 * L)) return false;
    const double nearest = w.sx < w.b0 ? r(w.b0) : w.sx > w.b1 ? r(w.b1) : -w.sy;
    w.key = w.sigma + nearest;
    return true;
  };
  // Pushes the window [b0, b1] (distances from vertex `origin`) of the edge local (f, k) into
  // every face across that edge.
  auto emit = [&](int f, int k, int origin, double b0, double b1, double sx, double sy, double sigma) {
    for (int i = adjacency.begin(f, k); i < adjacency.end(f, k); ++i) {
      const int g = adjacency.others[i];
      if (degenerate[g / 3]) continue;
      Window w{0, b0, b1, sx, sy, sigma, g};
      if (surface.faces[g / 3][g % 3] != origin) {
        const double L = len[g];
        w.b0 = L - b1;
        w.b1 = L - b0;
        w.sx = L - sx;
      }
      if (trim(w)) push(w);
    }
  };

  for (int s : sources) {
    if (dist[s] > 0.0) push({0, 0, 0, 0, 0, 0, -1 - s});
    dist[s] = 0.0;
  }

  while (!heap.empty()) {
    std::pop_heap(heap.begin(), heap.end(), std::greater<Entry>());
    const int slot = heap.back().second;
    heap.pop_back();
    Window w = pool[slot];
    free_slots.push_back(slot);
    if (w.code < 0) {  // a vertex becomes a pseudo-source
      const int v = -1 - w.code;
      if (dist[v] < w.sigma) continue;
      const double d = dist[v];
      for (int i = corner_offset[v]; i < corner_offset[v + 1]; ++i) {
        const int f = corners[i] / 3, c = corners[i] % 3, k = (c + 1) % 3;
        const Tri& t = surface.faces[f];
        relax(t[k], d + len[3 * f + c]);
        relax(t[(k + 1) % 3], d + len[3 * f + (c + 2) % 3]);
        if (!degenerate[f]) emit(f, k, t[k], 0.0, len[3 * f + k], cx[3 * f + k], -cy[3 * f + k], d);
      }
      continue;
    }
    if (!trim(w)) continue;
    ++windows;
    const int f = w.code / 3, k = w.code % 3;
    const Tri& t = surface.faces[f];
    const int A = t[k], C = t[(k + 2) % 3];
    const double L = len[w.code], px = cx[w.code], py = cy[w.code];
    const double sx = w.sx, sy = w.sy;
    // Trim against the opposite vertex C, then against the windows already propagated through
    // this edge into this face (their paths exist; where one is shorter, w carries nothing).
    if (const double dC = dist[C]; dC < kInf && !trim_by_point(w, px, py, dC, w.b0, w.b1, L, false)) continue;
    bool alive = true;
    for (int i = done_head[w.code]; i >= 0 && alive; i = done[i].next) {
      const Window& o = done[i].w;
      const double lo = std::max(w.b0, o.b0), hi = std::min(w.b1, o.b1);
      if (hi <= lo) continue;
      alive = trim_by_point(w, o.sx, o.sy, o.sigma, lo, hi, L, true);
    }
    if (!alive) continue;
    done.push_back({w, done_head[w.code]});
    done_head[w.code] = static_cast<int>(done.size()) - 1;
    // Where the ray from s through C crosses the edge line.
    const double xc = sx + (px - sx) * (-sy) / (py - sy);
    const double tol = 1e-10 * L;
    if (w.b0 - tol <= xc && xc <= w.b1 + tol) relax(C, w.sigma + norm2(px - sx, py - sy));
    auto cross = [](double ax, double ay, double bx, double by) { return ax * by - ay * bx; };
    if (w.b0 < xc) {  // child on edge A -> C
      const double lac = len[3 * f + (k + 2) % 3];
      const double ux = px / lac, uy = py / lac;
      auto mu = [&](double x) { return cross(sx, sy, x - sx, -sy) / cross(ux, uy, x - sx, -sy); };
      const double m0 = std::clamp(mu(w.b0), 0.0, lac);
      const double m1 = xc <= w.b1 ? lac : std::clamp(mu(w.b1), 0.0, lac);
      if (m1 - m0 > 1e-12 * lac)
        emit(f, (k + 2) % 3, A, m0, m1, sx * ux + sy * uy, -std::abs(cross(ux, uy, sx, sy)), w.sigma);
    }
    if (xc < w.b1) {  // child on edge C -> B
      const double lcb = len[3 * f + (k + 1) % 3];
      const double vx = (L - px) / lcb, vy = -py / lcb;
      const double qx = sx - px, qy = sy - py;
      auto mu = [&](double x) { return cross(qx, qy, x - sx, -sy) / cross(vx, vy, x - sx, -sy); };
      const double m0 = xc >= w.b0 ? 0.0 : std::clamp(mu(w.b0), 0.0, lcb);
      const double m1 = std::clamp(mu(w.b1), 0.0, lcb);
      if (m1 - m0 > 1e-12 * lcb)
        emit(f, (k + 1) % 3, C, m0, m1, qx * vx + qy * vy, -std::abs(cross(vx, vy, qx, qy)), w.sigma);
    }
  }
  t_window_count = windows;
  return dist;
}

ExactSolver::ExactSolver(const Surface& surface) : impl_(std::make_unique<const Impl>(surface)) {}
ExactSolver::~ExactSolver() = default;
ExactSolver::ExactSolver(ExactSolver&&) noexcept = default;
ExactSolver& ExactSolver::operator=(ExactSolver&&) noexcept = default;

std::vector<double> ExactSolver::distance(const std::vector<int>& sources) const { return impl_->solve(sources); }

long long ExactSolver::last_window_count() { return t_window_count; }

}  // namespace graft::geodesic
