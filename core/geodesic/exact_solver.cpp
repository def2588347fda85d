// Exact polyhedral geodesics by window propagation.
//
// No exact window-propagation solver (MMP, Surazhsky-Kirsanov, Chen-Han, ICH, VTP) is packaged
// in Debian 12; CGAL's Surface_mesh_shortest_path is, but it is several times too slow for a
// whole descriptor. So this is our own, in the Chen-Han / Xin-Wang (ICH) family:
//   - A window is an interval [b0, b1] of one edge, seen from an unfolded (pseudo-)source s at
//     distance sigma; it propagates into the face across that edge and splits into at most two
//     children on the face's other two edges. Windows never intersect one another (unlike MMP).
//   - Every window carries real paths, so every vertex distance it gives is an upper bound.
//     Windows are trimmed and pruned against those bounds (the part of a window where going
//     through an edge endpoint A or B is shorter can never carry a shortest path; along the edge
//     the difference is monotone, so the cut point solves a linear equation).
//   - Saddle vertices (angle sum >= 2 pi), boundary and non-manifold vertices, and sources become
//     pseudo-sources: geodesics may bend around them, so they emit full-edge windows.
//   - Windows are processed in order of their nearest point (Dijkstra-like); the order only
//     affects speed, never the result, since pruning uses upper bounds only.
// Many sources make this cheap: windows from the nearest source quickly prune the others.
#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

#include "core/geodesic/geodesic.hpp"
#include "core/geodesic/mesh_topology.hpp"

namespace graft::geodesic {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kTwoPi = 6.283185307179586476925286766559;
thread_local long long t_window_count = 0;

struct Window {
  double key;     // sigma + the distance from s to the nearest point of [b0, b1]
  double b0, b1;  // the interval, as distances from the edge's start vertex
  double sx, sy;  // the unfolded source in the edge frame (start at 0, end at (len, 0)); sy <= 0
  double sigma;   // the source's own distance
  int code;       // 3f + k: propagate into face f across its local edge k; -1 - v: vertex event
  bool operator>(const Window& o) const { return key > o.key; }
};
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
    for (int k = 0; k < 3; ++k) l[k] = len[3 * f + k] = (surface.vertices[t[(k + 1) % 3]] - surface.vertices[t[k]]).norm();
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

std::vector<double> ExactSolver::Impl::solve(const std::vector<int>& sources) const {
  detail::validate_sources(sources, surface.num_vertices());
  std::vector<double> dist(surface.num_vertices(), kInf);
  std::priority_queue<Window, std::vector<Window>, std::greater<Window>> queue;
  long long windows = 0;

  auto relax = [&](int v, double d) {
    if (d < dist[v]) {
      dist[v] = d;
      if (pseudo[v]) queue.push({d, 0, 0, 0, 0, d, -1 - v});
    }
  };
  // Trims w against the distances of its edge's end vertices; false when nothing is left.
  auto trim = [&](Window& w) {
    const int f = w.code / 3, k = w.code % 3;
    const double L = len[w.code];
    const double dA = dist[surface.faces[f][k]], dB = dist[surface.faces[f][(k + 1) % 3]];
    auto r = [&](double x) { return std::hypot(x - w.sx, w.sy); };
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
      if (trim(w)) queue.push(w);
    }
  };

  for (int s : sources) {
    if (dist[s] > 0.0) queue.push({0, 0, 0, 0, 0, 0, -1 - s});
    dist[s] = 0.0;
  }

  while (!queue.empty()) {
    Window w = queue.top();
    queue.pop();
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
    // Where the ray from s through C crosses the edge line.
    const double xc = sx + (px - sx) * (-sy) / (py - sy);
    const double tol = 1e-10 * L;
    if (w.b0 - tol <= xc && xc <= w.b1 + tol) relax(C, w.sigma + std::hypot(px - sx, py - sy));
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
