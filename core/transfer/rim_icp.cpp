// Aligning a patch to its hole: the ring choice (Eq. 5-6), the whole-region fit, the rim ICP (Sec. 6.1).
#include "core/transfer/align.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <numeric>
#include <queue>
#include <string>

#include "core/mesh/topology.hpp"
#include "core/transfer/detail.hpp"
#include "core/util/error.hpp"
#include "core/transfer/region_fit.hpp"

namespace graft::transfer {

namespace {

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
  Rows(const Eigen::MatrixXd& m, const std::vector<int>& rows)
      : dims(static_cast<int>(m.cols())), data(rows.size() * m.cols()) {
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
Eigen::MatrixXd static_costs(const MatchWeights& w, double radius, const Features& input,
                             const std::vector<int>& loop_in, const Features& target, const std::vector<int>& ring_tg,
                             const Eigen::MatrixXd& distance) {
  Eigen::MatrixXd c =
      Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(loop_in.size()), static_cast<Eigen::Index>(ring_tg.size()));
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

// What every step of one alignment shares: the hole's loop and frame, the ring chosen, the coarse
// start and the terms of Eq. 8 that do not move with the transform.
struct AlignFrame {
  std::vector<int> loop_in;  // the hole's loop, input vertices
  std::vector<Vec3> loop_pts;
  Vec3 loop_center = Vec3::Zero();
  double radius = 0.0;    // the loop's mean radius (Eq. 8's unit)
  std::vector<int> ring;  // the ring chosen, target vertices
  std::vector<Vec3> ring_pts;
  Vec3 inner_centroid = Vec3::Zero();  // area-weighted centroid of the patch inside the ring, target coordinates
  double coarse_scale = 1.0;
  Similarity coarse;
  Eigen::MatrixXd distance;  // descriptor distances, loop vertex x ring vertex
  Eigen::MatrixXd fixed;     // static_costs over those
  // The hole's side: the loop's normal (vector area), signed towards the removed part's centroid,
  // and how far that centroid stands off the loop's plane, in loop radii.
  Vec3 hole_normal = Vec3::Zero();
  double hole_side = 0.0;

  // How far a transformed patch's centroid stands on the removed part's side, in loop radii.
  double side(const Similarity& t) const { return (t.apply(inner_centroid) - loop_center).dot(hole_normal) / radius; }
  IcpRun icp(const Features& input, const Features& target, const Similarity& start, const AlignOptions& o) const {
    return run_icp(input, loop_in, target, ring, radius, coarse_scale, start, o, fixed);
  }
};

void frame_loop(const Features& input, const Cut& cut, const Hole& h, AlignFrame& f) {
  for (int v : h.loop) {
    f.loop_in.push_back(cut.source[v]);
    f.loop_pts.push_back(input.position[cut.source[v]]);
  }
  f.loop_center = mean_of(f.loop_pts);
  double radius = 0.0;
  for (const auto& p : f.loop_pts) radius += (p - f.loop_center).norm();
  f.radius = std::max(radius / static_cast<double>(f.loop_pts.size()), 1e-12);
}

// Eq. 5-6: the ring whose descriptors are closest to the hole boundary's (into out.ring and
// out.ring_cost); returns the patch's rings, target vertices.
std::vector<std::vector<int>> choose_ring(const Features& input, const Features& target, const Patch& patch,
                                          const AlignOptions& o, const AlignFrame& f, Alignment& out) {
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
    const Rows loop_rows(*input.descriptor, f.loop_in);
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
  return rings;
}

// Coarse: scale by the areas the selection and the patch inside the chosen ring cover, translate
// the ring's centroid onto the hole boundary's.
void coarse_fit(const Features& target, const Patch& patch, const Hole& h, int chosen, AlignFrame& f) {
  double inner_area = 0.0;
  Vec3 inner_centroid = Vec3::Zero();
  const TriMesh& pt = patch.target->tri();
  for (std::size_t k = 0; k < patch.tris.size(); ++k) {
    const Tri& t = patch.tris[k];
    if (patch.ring[t[0]] >= chosen && patch.ring[t[1]] >= chosen && patch.ring[t[2]] >= chosen) {
      const double a = pt.calc_face_area(TriMesh::FaceHandle(patch.faces[k]));
      inner_area += a;
      inner_centroid += a *
                        (target.position[patch.source[t[0]]] + target.position[patch.source[t[1]]] +
                         target.position[patch.source[t[2]]]) /
                        3.0;
    }
  }
  if (inner_area > 0) inner_centroid /= inner_area;
  f.inner_centroid = inner_centroid;
  f.coarse_scale = std::sqrt(h.area / std::max(inner_area, 1e-300));
  for (int x : f.ring) f.ring_pts.push_back(target.position[x]);
  f.coarse.scale = f.coarse_scale;
  f.coarse.translation = f.loop_center - f.coarse_scale * mean_of(f.ring_pts);
}

void frame_costs_and_side(const Features& input, const Features& target, const Hole& h, const AlignOptions& o,
                          AlignFrame& f) {
  if (o.weights.semantic != 0) {
    f.distance = row_distances(Rows(*input.descriptor, f.loop_in), Rows(*target.descriptor, f.ring));
  } else {
    f.distance =
        Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(f.loop_in.size()), static_cast<Eigen::Index>(f.ring.size()));
  }
  f.fixed = static_costs(o.weights, f.radius, input, f.loop_in, target, f.ring, f.distance);
  Vec3 hole_normal = Vec3::Zero();
  const std::vector<Vec3>& loop_pts = f.loop_pts;
  for (std::size_t k = 0; k < loop_pts.size(); ++k) {
    hole_normal += (loop_pts[k] - f.loop_center).cross(loop_pts[(k + 1) % loop_pts.size()] - f.loop_center);
  }
  if (hole_normal.norm() > 0) hole_normal.normalize();
  double hole_side = (h.centroid - f.loop_center).dot(hole_normal) / f.radius;
  if (hole_side < 0) {
    hole_normal = -hole_normal;
    hole_side = -hole_side;
  }
  f.hole_normal = hole_normal;
  f.hole_side = hole_side;
}

// Moving the ring's centre to where the rim fit put it turns the part about the rim's centre (a
// centre moved sideways by a tenth of a leg's length turns it by several degrees). A rotation
// about the landed centre, a share of the least one that points the part back along `goal` (seen
// from the rim's centre), brings it back to `max_turn_deg` off: the seam stays where the rim put
// it, and the direction within the rim ICP's bound of the region's. True when it turned.
bool restore_direction(const AlignFrame& f, const Vec3& ring_center, const Vec3& goal, double max_turn_deg,
                       Similarity& t) {
  const Vec3 landed = t.apply(ring_center);
  const Vec3 tip = t.apply(f.inner_centroid) - landed;
  const double length = tip.norm();
  if (length <= 0 || goal.norm() <= 0) return false;
  // The point at `length` from the landed centre on the ray from the rim's centre along `goal`.
  const Vec3 off = f.loop_center - landed;
  const double b = off.dot(goal), disc = b * b - (off.squaredNorm() - length * length);
  if (disc < 0) return false;
  const double along = -b + std::sqrt(disc);
  if (along <= 0) return false;
  const Vec3 want = off + along * goal;
  // Only as far as the bound: a part within `max_turn_deg` of the region's direction is left as the
  // rim put it (each degree turned back tilts its ring off the rim, a wider gap for the soft ICP).
  const Eigen::AngleAxisd back(Eigen::Quaterniond::FromTwoVectors(tip, want));
  const double off_deg =
      std::acos(std::clamp((tip + landed - f.loop_center).normalized().dot(goal), -1.0, 1.0)) * 180.0 / M_PI;
  if (off_deg <= max_turn_deg) return false;
  const double share = (off_deg - max_turn_deg) / off_deg;
  t.rotation = Eigen::AngleAxisd(share * back.angle(), back.axis()).toRotationMatrix() * t.rotation;
  t.translation = landed - t.scale * (t.rotation * ring_center);
  return true;
}

// A part that stands off its rim (a head, a leg) has a direction to keep: the whole-region fit
// gives it, and the rim ICP refines the seam from there, kept only within a bounded rotation of
// it (every rotation the rim leaves free, a round rim's twist and tilts, stays the region's).
// False when the region gives no fit.
bool align_from_region(const Features& input, const Cut& cut, int hole, const Features& target, const Patch& patch,
                       const AlignOptions& o, const AlignFrame& f, Alignment& r) {
  const RegionFit region = fit_region(input, cut, hole, target, patch, r.ring, f.coarse_scale);
  if (!region.ok) return false;
  r.from_region = true;
  // The part's direction under a transform: rim centre to the new part's centroid.
  auto direction = [&](const Similarity& t) {
    const Vec3 d = t.apply(f.inner_centroid) - f.loop_center;
    return d.norm() > 0 ? Vec3(d.normalized()) : d;
  };
  const Vec3 goal = direction(region.transform);
  auto turn = [&](const Similarity& t) {
    return std::acos(std::clamp(direction(t).dot(goal), -1.0, 1.0)) * 180.0 / M_PI;
  };
  IcpRun best = f.icp(input, target, region.transform, o);
  const double rotated =
      Eigen::AngleAxisd(best.transform.rotation * region.transform.rotation.transpose()).angle() * 180.0 / M_PI;
  if (rotated <= o.max_turn_deg) {
    r.turn_deg = turn(best.transform);
  } else {
    // The rim fit turns the part further than allowed: its rotation clamped to the bound (the
    // same axis, `max_turn_deg` of angle from the region's), its scale kept, and the ring's
    // centre put where the rim fit put it. The seam's soft ICP closes the rest.
    const Eigen::AngleAxisd delta(best.transform.rotation * region.transform.rotation.transpose());
    const Vec3 ring_center = mean_of(f.ring_pts);
    const Vec3 landed = best.transform.apply(ring_center);
    Similarity clamped = best.transform;
    clamped.rotation =
        Eigen::AngleAxisd(o.max_turn_deg * M_PI / 180.0, delta.axis()).toRotationMatrix() * region.transform.rotation;
    clamped.translation = landed - clamped.scale * (clamped.rotation * ring_center);
    if (o.keep_region_direction) r.turned_back = restore_direction(f, ring_center, goal, o.max_turn_deg, clamped);
    best.transform = clamped;
    best.rms = region.rms;
    r.turn_deg = turn(best.transform);
    r.rim_refined = false;
  }
  r.side = f.side(best.transform);
  r.transform = best.transform;
  r.iterations = best.iterations;
  r.residual = best.residual;
  r.rms = best.rms;
  return true;
}

// The new part replaces the removed one, so it lies on the removed part's side of the hole
// loop. Rim-to-ring matching cannot tell the sides apart (a tube's loop and a ring fit each
// other as well turned over, normals included): a patch turned over lies inside the kept part.
// Then each start is tried again turned half round an axis in the loop's plane, and the best run
// on the removed part's side is kept (none: `best` as it was). True when turned.
bool turn_to_removed_side(const Features& input, const Features& target, const AlignOptions& o, const AlignFrame& f,
                          const std::vector<Similarity>& starts, IcpRun& best) {
  // Half turn about the axis from the loop's centre towards its first vertex (in the plane).
  Vec3 axis = f.loop_pts[0] - f.loop_center;
  axis -= axis.dot(f.hole_normal) * f.hole_normal;
  if (axis.norm() <= 0) return false;
  axis.normalize();
  const Eigen::Matrix3d half = Eigen::AngleAxisd(M_PI, axis).toRotationMatrix();
  bool found = false;
  IcpRun turned_best;
  for (const Similarity& s0 : starts) {
    Similarity t = s0;
    t.rotation = half * s0.rotation;
    t.translation = half * (s0.translation - f.loop_center) + f.loop_center;
    const IcpRun run = f.icp(input, target, t, o);
    if (f.side(run.transform) > 0 && (!found || run.residual < turned_best.residual)) {
      turned_best = run;
      found = true;
    }
  }
  if (found) best = turned_best;
  return found;
}

// The rim alone (the paper's Sec. 6.1): ICP from the coarse start and, with descriptors, from a
// start whose first pairs come from the descriptors alone; then the removed part's side.
void align_by_rim(const Features& input, const Features& target, const AlignOptions& o, const AlignFrame& f,
                  Alignment& out) {
  IcpRun best = f.icp(input, target, f.coarse, o);
  std::vector<Similarity> starts{f.coarse};
  if (o.weights.semantic > 0) {
    // The descriptor-only start finds the rotation when the coarse start is far off (a target in
    // another pose or orientation).
    AlignOptions semantic_only = o;
    semantic_only.weights = {0.0, 0.0, 0.0, 1.0};
    semantic_only.max_iterations = 1;
    const IcpRun seed =
        run_icp(input, f.loop_in, target, f.ring, f.radius, f.coarse_scale, f.coarse, semantic_only,
                static_costs(semantic_only.weights, f.radius, input, f.loop_in, target, f.ring, f.distance));
    const IcpRun other = f.icp(input, target, seed.transform, o);
    if (other.residual < best.residual) best = other;
    starts.push_back(seed.transform);
  }
  out.side = f.side(best.transform);
  if (f.hole_side > kSideMargin && out.side < 0 && turn_to_removed_side(input, target, o, f, starts, best)) {
    out.side = f.side(best.transform);
    out.turned = true;
  }
  out.transform = best.transform;
  out.iterations = best.iterations;
  out.residual = best.residual;
  out.rms = best.rms;
}

}  // namespace

Alignment align_patch(const Features& input, const Cut& cut, int hole, const Features& target, const Patch& patch,
                      const AlignOptions& o) {
  const Hole& h = cut.holes.at(hole);
  AlignFrame f;
  frame_loop(input, cut, h, f);
  Alignment out;
  const std::vector<std::vector<int>> rings = choose_ring(input, target, patch, o, f, out);
  f.ring = rings[out.ring];
  coarse_fit(target, patch, h, out.ring, f);
  frame_costs_and_side(input, target, h, o, f);

  const bool deep = f.hole_side >= o.min_region_depth;
  if (o.whole_region && deep && align_from_region(input, cut, hole, target, patch, o, f, out)) return out;
  align_by_rim(input, target, o, f, out);
  // Between a cap and a part (a short thick leg, a stub of a fin) neither fit is sure to hold: both
  // are made, and the one whose part points closer to where the removed part did is kept.
  if (o.whole_region && !deep && f.hole_side >= o.min_compared_depth) {
    const Vec3 removed = (h.centroid - f.loop_center).normalized();
    auto off = [&](const Alignment& r) {
      const Vec3 d = r.transform.apply(f.inner_centroid) - f.loop_center;
      return d.norm() > 0 ? std::acos(std::clamp(d.normalized().dot(removed), -1.0, 1.0)) : M_PI;
    };
    Alignment alt = out;
    if (align_from_region(input, cut, hole, target, patch, o, f, alt) && off(alt) < off(out)) return alt;
  }
  return out;
}

}  // namespace graft::transfer
