#include "core/transfer/swap.hpp"

#include <algorithm>
#include <chrono>

#include "core/mesh/topology.hpp"
#include "core/transfer/seam_cgal.hpp"

namespace graft::transfer {

namespace {
double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

std::vector<int> grow_region(const Mesh& mesh, const std::vector<int>& region, double overlap, int max_rings) {
  std::vector<int> out = region;
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  if (overlap <= 0 || out.empty()) return out;
  const auto area = vertex_areas(mesh);
  double base = 0.0;
  for (int v : out) base += area[v];
  double now = base;
  for (int r = 0; r < max_rings && now < (1.0 + overlap) * base; ++r) {
    const auto ring = k_ring(mesh, out, 1);
    if (ring.empty()) break;
    for (int v : ring) now += area[v];
    out.insert(out.end(), ring.begin(), ring.end());
    std::sort(out.begin(), out.end());
  }
  return out;
}

SwapResult swap_region(const Mesh& input, const Eigen::MatrixXd& input_descriptor, const std::vector<int>& selection,
                       const Mesh& target, const Eigen::MatrixXd& target_descriptor, const std::vector<int>& region,
                       const SwapOptions& options) {
  SwapResult result;
  SwapReport& report = result.report;
  const auto t0 = std::chrono::steady_clock::now();
  const Features fin = compute_features(input, input_descriptor);
  const Features ftg = compute_features(target, target_descriptor);
  const Cut cut = cut_selection(input, selection);
  const auto patches = extract_patches(target, grow_region(target, region, options.overlap));
  report.components = static_cast<int>(cut.holes.size());
  report.patches = static_cast<int>(patches.size());
  report.patch_of_hole = pair_patches(cut, patches);
  std::vector<Part> parts;
  for (int h = 0; h < report.components; ++h) {
    const Patch& patch = patches[report.patch_of_hole[h]];
    Part part;
    part.hole = h;
    part.patch = &patch;
    part.alignment = align_patch(fin, cut, h, ftg, patch, options.align);
    report.alignments.push_back(part.alignment);
    report.rings = std::max(report.rings, part.alignment.ring);
    parts.push_back(std::move(part));
  }
  report.align_ms = ms_since(t0);
  const auto t1 = std::chrono::steady_clock::now();
  Fused fused = fuse(cut, fin, ftg, parts, options.fuse);
  report.fuse_ms = ms_since(t1);
  report.seams = fused.seams;
  report.seam_rings = fused.seam_rings;
  for (const auto& s : fused.seams) report.max_gap = std::max(report.max_gap, s.max_gap);
  result.mesh = std::move(fused.mesh);
  result.mesh.origin = input.origin;
  return result;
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
