#include "core/transfer/swap.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <unordered_map>

#include <tbb/parallel_for.h>

#include "core/mesh/topology.hpp"
#include "core/transfer/detail.hpp"
#include "core/transfer/seam_cgal.hpp"
#include "core/util/error.hpp"
#include "core/util/timing.hpp"

namespace graft::transfer {

namespace {
// The least area of a region split between holes, as a fraction of the holes' removed area.
constexpr double kShareOfHole = 0.6;

// The region split by the nearest hole (its centroid and loop) after the global coarse
// translate + scale of pair_patches; each share cut into patches.
std::vector<Patch> split_region(const Cut& cut, const Mesh& target, const std::vector<int>& region) {
  const TriMesh& tri = target.tri();
  auto point = [&](int v) {
    const auto& p = tri.point(TriMesh::VertexHandle(v));
    return Vec3(p[0], p[1], p[2]);
  };
  // Region area and centroid from its vertices (the patches' faces are not known yet).
  const auto area = vertex_areas(target);
  double area_r = 0.0, area_s = 0.0;
  Vec3 cr = Vec3::Zero(), cs = Vec3::Zero();
  for (int v : region) {
    area_r += area[v];
    cr += area[v] * point(v);
  }
  for (const auto& h : cut.holes) {
    area_s += h.area;
    cs += h.area * h.centroid;
  }
  cr /= std::max(area_r, 1e-300);
  cs /= std::max(area_s, 1e-300);
  const double scale = std::sqrt(area_s / std::max(area_r, 1e-300));
  // Sample points of each hole: its area centroid and its boundary loop.
  std::vector<Vec3> sample;
  std::vector<int> sample_hole;
  for (int h = 0; h < static_cast<int>(cut.holes.size()); ++h) {
    sample.push_back(cut.holes[h].centroid);
    sample_hole.push_back(h);
    const TriMesh& it = cut.input->tri();
    for (int v : cut.holes[h].loop) {
      const auto& p = it.point(TriMesh::VertexHandle(cut.source[v]));  // the input's, not the target's
      sample.emplace_back(p[0], p[1], p[2]);
      sample_hole.push_back(h);
    }
  }
  std::vector<std::vector<int>> share(cut.holes.size());
  for (int v : region) {
    const Vec3 q = cs + scale * (point(v) - cr);
    double best = std::numeric_limits<double>::infinity();
    int arg = 0;
    for (std::size_t k = 0; k < sample.size(); ++k) {
      const double d = (sample[k] - q).squaredNorm();
      if (d < best) {
        best = d;
        arg = sample_hole[k];
      }
    }
    share[arg].push_back(v);
  }
  // The region must hold about a part's worth per hole, the meshes' sizes compared by their whole
  // areas: one hand's region split between two wrists would give each half a hand (the region's
  // own area cannot tell, it is what the coarse scale above divides by).
  const double mesh_scale2 = surface_area(*cut.input) / std::max(surface_area(target), 1e-300);
  if (area_r * mesh_scale2 < kShareOfHole * area_s) return {};
  std::vector<Patch> out;
  for (const auto& s : share) {
    if (s.empty()) continue;
    for (auto& p : extract_patches(target, s)) out.push_back(std::move(p));
  }
  return out;
}

// The region split by meaning: the faces of the region carrying the label that covers most of
// the removed parts, in their connected pieces (four legs joined by a strip of belly in the
// query's answer are four pieces of "leg"), each grown back by the overlap and cut into patches.
// Empty when the label has fewer pieces than there are holes.
std::vector<Patch> split_by_label(const Cut& cut, const Mesh& target, const std::vector<int>& region, double overlap) {
  const Mesh& input = *cut.input;
  if (!input.has_labels() || !target.has_labels()) return {};
  const TriMesh& it = input.tri();
  std::unordered_map<int, double> area_of;
  for (int f : cut.removed_faces) {
    const int l = input.face_label(f);
    if (l != Labels::kNone) area_of[l] += it.calc_face_area(TriMesh::FaceHandle(f));
  }
  int label = Labels::kNone;
  double most = 0.0;
  for (const auto& [l, a] : area_of) {
    if (a > most || (a == most && l < label)) {
      most = a;
      label = l;
    }
  }
  if (label == Labels::kNone) return {};
  const int own = target.labels().find(input.label_names()[label]);
  if (own == Labels::kNone) return {};
  std::vector<char> in_region(target.num_vertices(), 0);
  for (int v : region) in_region[v] = 1;
  std::vector<int> faces;
  const TriMesh& tt = target.tri();
  for (int f = 0; f < target.num_faces(); ++f) {
    if (target.face_label(f) != own) continue;
    bool all = true;
    for (auto vh : tt.fv_range(TriMesh::FaceHandle(f))) all = all && in_region[vh.idx()];
    if (all) faces.push_back(f);
  }
  const auto pieces = detail::face_components(target, faces, nullptr);
  if (pieces.size() < cut.holes.size()) return {};
  std::vector<Patch> out;
  for (const auto& piece : pieces) {
    std::vector<int> vertices;
    for (int f : piece) {
      for (auto vh : tt.fv_range(TriMesh::FaceHandle(f))) vertices.push_back(vh.idx());
    }
    detail::sort_unique(vertices);
    try {
      for (auto& p : extract_patches(target, grow_region(target, vertices, overlap))) out.push_back(std::move(p));
    } catch (const InputError&) {
      // A piece too small to be a disk: skipped.
    }
  }
  return out;
}

// The connected pieces of the faces with every vertex in `region` (before any cleaning).
std::size_t swap_region_pieces(const Mesh& target, const std::vector<int>& region) {
  const TriMesh& tri = target.tri();
  std::vector<char> inside(tri.n_vertices(), 0), seen(tri.n_faces(), 0);
  for (int v : region) inside[v] = 1;
  std::vector<int> faces;
  for (int v : region) {
    for (auto fh : tri.vf_range(TriMesh::VertexHandle(v))) {
      if (seen[fh.idx()]) continue;
      seen[fh.idx()] = 1;
      bool all = true;
      for (auto vh : tri.fv_range(fh)) all = all && inside[vh.idx()];
      if (all) faces.push_back(fh.idx());
    }
  }
  detail::sort_unique(faces);  // each face is listed once: only sorted
  return detail::face_components(target, faces, nullptr).size();
}

}  // namespace

Similarity adjust_around_rim(const Similarity& t, const std::vector<Vec3>& rim, const Vec3& removed_centroid,
                             const Adjustment& a) {
  if (a.identity() || rim.size() < 3) return t;
  Vec3 c = Vec3::Zero();
  for (const auto& p : rim) c += p;
  c /= static_cast<double>(rim.size());
  Vec3 normal = Vec3::Zero();
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (std::size_t k = 0; k < rim.size(); ++k) {
    normal += (rim[k] - c).cross(rim[(k + 1) % rim.size()] - c);
    cov += (rim[k] - c) * (rim[k] - c).transpose();
  }
  if (normal.norm() == 0) return t;
  normal.normalize();
  if ((removed_centroid - c).dot(normal) < 0) normal = -normal;
  // The tilt axis: the rim's longest direction, in its plane.
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  Vec3 axis = eig.eigenvectors().col(2);
  axis -= axis.dot(normal) * normal;
  if (axis.norm() == 0) axis = normal.unitOrthogonal();
  axis.normalize();
  const Eigen::Matrix3d r = Eigen::AngleAxisd(a.tilt_deg * M_PI / 180.0, axis).toRotationMatrix() *
                            Eigen::AngleAxisd(a.twist_deg * M_PI / 180.0, normal).toRotationMatrix();
  Similarity out;
  out.scale = a.scale * t.scale;
  out.rotation = r * t.rotation;
  out.translation = a.scale * (r * (t.translation - c)) + c;
  return out;
}

std::vector<int> grow_region(const Mesh& mesh, const std::vector<int>& region, double overlap, int max_rings) {
  std::vector<int> out = region;
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  if (overlap <= 0 || out.empty()) return out;
  // Only the region and its rings are visited. A vertex's area is a third of its faces' areas,
  // summed in face order (as a scan over every face sums it).
  const TriMesh& tri = mesh.tri();
  std::vector<int> faces;
  std::vector<double> third;  // a third of a face's area, computed once per face
  detail::Scratch slot(tri.n_faces());
  auto area = [&](int v) {
    faces.clear();
    const auto start = tri.halfedge_handle(TriMesh::VertexHandle(v));
    if (start.is_valid()) {  // the faces around v, without a circulator
      auto h = start;
      do {
        const auto f = tri.face_handle(h);
        if (f.is_valid()) faces.push_back(f.idx());
        h = tri.next_halfedge_handle(tri.opposite_halfedge_handle(h));
      } while (h != start);
    }
    // A handful of faces: sorted by insertion (std::sort's setup costs more at this size).
    for (std::size_t i = 1; i < faces.size(); ++i) {
      const int f = faces[i];
      std::size_t j = i;
      for (; j > 0 && faces[j - 1] > f; --j) faces[j] = faces[j - 1];
      faces[j] = f;
    }
    double a = 0.0;
    for (int f : faces) {
      if (slot[f] < 0) {
        slot.set(f, static_cast<int>(third.size()));
        third.push_back(tri.calc_face_area(TriMesh::FaceHandle(f)) / 3.0);
      }
      a += third[slot[f]];
    }
    return a;
  };
  detail::Scratch in(tri.n_vertices());  // >= 0: in the grown region
  double base = 0.0;
  for (int v : out) {
    base += area(v);
    in.set(v, 1);
  }
  double now = base;
  std::vector<int> frontier = out, ring;
  for (int r = 0; r < max_rings && now < (1.0 + overlap) * base; ++r) {
    // The next ring: neighbours of the last one not yet in (those of older rings are all in).
    ring.clear();
    for (int v : frontier) {
      for (auto w : tri.vv_range(TriMesh::VertexHandle(v))) {
        if (in[w.idx()] < 0) {
          in.set(w.idx(), 1);
          ring.push_back(w.idx());
        }
      }
    }
    if (ring.empty()) break;
    detail::sort_unique(ring);  // each vertex is listed once: only sorted
    for (int v : ring) now += area(v);
    const auto middle = static_cast<long>(out.size());
    out.insert(out.end(), ring.begin(), ring.end());
    std::inplace_merge(out.begin(), out.begin() + middle, out.end());
    frontier = ring;
  }
  return out;
}

AlignedParts align_parts(const Cut& cut, const Features& fin, const Mesh& target, const Features& ftg,
                         const std::vector<int>& region, const SwapOptions& options) {
  AlignedParts out;
  const std::vector<int> grown = grow_region(target, region, options.overlap);
  auto& patches = out.patches;
  // Fewer pieces than holes: a region component may span several holes' worth (a query that
  // joins two legs near the belly). Split it: first by meaning (the pieces of the removed
  // parts' label within the region), then by place. Whether the grown region's faces form
  // fewer pieces than holes is known before they are cut into patches (cleaning them into disks,
  // most of the cut's cost, only drops or pinches off pieces): then the label split comes first
  // and the whole region is cut only if it fails.
  const std::size_t holes = cut.holes.size();
  bool split = false;
  if (swap_region_pieces(target, grown) < holes) {
    auto by_label = split_by_label(cut, target, region, options.overlap);
    if (by_label.size() >= holes) {
      patches = std::move(by_label);
      split = true;
    }
  }
  if (!split) patches = extract_patches(target, grown);
  if (!split && patches.size() < holes) {
    auto by_label = split_by_label(cut, target, region, options.overlap);
    if (by_label.size() >= holes) {
      patches = std::move(by_label);
    } else {
      try {
        auto split = split_region(cut, target, grown);
        if (split.size() > patches.size()) patches = std::move(split);
      } catch (const InputError&) {
        // A share that is no usable disk: keep the unsplit patches.
      }
    }
  }
  out.patch_of_hole = pair_patches(cut, patches, fin, ftg);
  // Each hole's alignment reads only the two meshes and its own patch: the holes are aligned in
  // parallel (the same results in any order).
  const int nh = static_cast<int>(cut.holes.size());
  out.parts.resize(nh);
  tbb::parallel_for(0, nh, [&](int h) {
    Part& part = out.parts[h];
    part.hole = h;
    part.patch = &patches[out.patch_of_hole[h]];
    part.alignment = align_patch(fin, cut, h, ftg, *part.patch, options.align);
  });
  for (int h = 0; h < nh; ++h) {
    Part& part = out.parts[h];
    if (!options.adjust.identity()) {
      std::vector<Vec3> rim;
      for (int v : cut.holes[h].loop) rim.push_back(fin.position[cut.source[v]]);
      part.alignment.transform =
          adjust_around_rim(part.alignment.transform, rim, cut.holes[h].centroid, options.adjust);
    }
  }
  return out;
}

namespace {

// One try at the swap with one set of options: alignment, then fusion.
SwapResult attempt_swap(const Cut& cut, const Features& fin, const Mesh& target, const Features& ftg,
                        const std::vector<int>& region, const SwapOptions& options) {
  SwapResult result;
  SwapReport& report = result.report;
  const auto t0 = std::chrono::steady_clock::now();
  const AlignedParts aligned = align_parts(cut, fin, target, ftg, region, options);
  const std::vector<Part>& parts = aligned.parts;
  report.components = static_cast<int>(cut.holes.size());
  report.patches = static_cast<int>(aligned.patches.size());
  report.patch_of_hole = aligned.patch_of_hole;
  for (const Part& part : parts) {
    report.alignments.push_back(part.alignment);
    report.rings = std::max(report.rings, part.alignment.ring);
  }
  report.align_ms = ms_since(t0);
  const auto t1 = std::chrono::steady_clock::now();
  Fused fused = fuse(cut, fin, ftg, parts, options.fuse);
  report.fuse_ms = ms_since(t1);
  report.seams = fused.seams;
  report.seam_rings = fused.seam_rings;
  report.self_intersections = fused.self_intersections;
  report.donor_self_intersections = fused.donor_self_intersections;
  report.seam_max_dihedral_deg = fused.seam_max_dihedral_deg;
  report.seam_mean_dihedral_deg = fused.seam_mean_dihedral_deg;
  report.mean_dihedral_deg = fused.mean_dihedral_deg;
  for (const auto& s : fused.seams) report.max_gap = std::max(report.max_gap, s.max_gap);
  result.mesh = std::move(fused.mesh);
  return result;
}

}  // namespace

SwapResult swap_region(const Mesh& input, const Eigen::MatrixXd& input_descriptor, const std::vector<int>& selection,
                       const Mesh& target, const Eigen::MatrixXd& target_descriptor, const std::vector<int>& region,
                       const SwapOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  const Features fin = compute_features(input, input_descriptor);
  const Features ftg = compute_features(target, target_descriptor);
  const Cut cut = cut_selection(input, selection);
  const double prepare_ms = ms_since(t0);
  // A fused surface that intersects itself (or a try that fails) is tried again with other
  // settings before the user gets it: a part the first try turned back to the region's direction
  // left as the clamped rim fit put it (its ring closer to the rim: a narrower gap to close), a
  // narrower then a wider snapping band (the overlap decides how far the new part reaches over
  // the old surface), the patch cut at its border ring instead of Eq. 5-6's, a wider re-meshed
  // seam band.
  // The first clean try wins; none: the try with the fewest intersecting pairs.
  const SwapOptions& first = options;
  std::vector<SwapOptions> tries{first};
  const bool unturned_try = options.fuse.remesh && options.retries > 0 && first.align.keep_region_direction;
  if (unturned_try) {
    SwapOptions unturned = first;
    unturned.align.keep_region_direction = false;
    tries.push_back(unturned);
  }
  if (options.fuse.remesh && options.retries > 0) {
    // The later tries start from the unturned fit: they widen what closes a seam, and its seam
    // is the closer one.
    SwapOptions base = first;
    base.align.keep_region_direction = false;
    SwapOptions narrow = base;
    narrow.overlap = 0.5 * options.overlap;
    SwapOptions wide = base;
    wide.overlap = 2.0 * options.overlap;
    SwapOptions border = base;
    border.align.ring = 0;
    SwapOptions band = base;
    band.fuse.seam_rings = 2 * std::max(1, options.fuse.seam_rings);
    for (const SwapOptions& o : {narrow, wide, border, band}) {
      if (static_cast<int>(tries.size()) <= options.retries) tries.push_back(o);
    }
  }
  SwapResult best;
  bool have = false;
  double spent_align = 0.0, spent_fuse = 0.0;
  int ran = 0;
  std::string first_error;
  for (std::size_t k = 0; k < tries.size(); ++k) {
    ran = static_cast<int>(k) + 1;
    SwapResult r;
    try {
      r = attempt_swap(cut, fin, target, ftg, region, tries[k]);
    } catch (const InputError& e) {
      // Another try may fit (a seam that pinched, a ring that gave no disk); if none does, the
      // first try's error is the one the user gets.
      if (k == 0) first_error = e.what();
      continue;
    }
    spent_align += r.report.align_ms;
    spent_fuse += r.report.fuse_ms;
    r.report.attempts = static_cast<int>(k) + 1;
    if (k == 0 && unturned_try) {
      // The unturned try differs from the first only where the first turned a part back: else
      // it is the same try, and is left out.
      bool turned_back = false;
      for (const Alignment& a : r.report.alignments) turned_back = turned_back || a.turned_back;
      if (!turned_back) tries.erase(tries.begin() + 1);
    }
    if (!have || r.report.made_self_intersections() < best.report.made_self_intersections()) {
      best = std::move(r);
      have = true;
    }
    if (best.report.made_self_intersections() == 0) break;
  }
  if (!have) throw InputError(first_error);
  best.report.tries = ran;
  best.report.align_ms = prepare_ms + spent_align;
  best.report.fuse_ms = spent_fuse;
  best.mesh.origin = input.origin;
  return best;
}

SurfaceCheck check_surface(const Mesh& mesh) {
  SurfaceCheck c;
  c.components = connected_components(mesh).count;
  c.boundary_loops = static_cast<int>(boundary_loops(mesh).size());
  c.manifold = true;
  for (auto vh : mesh.tri().vertices()) c.manifold = c.manifold && mesh.tri().is_manifold(vh);
  c.self_intersections = count_self_intersections(mesh.to_surface());
  return c;
}

}  // namespace graft::transfer
