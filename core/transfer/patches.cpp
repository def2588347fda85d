// The target region as patches (manifold disks with rings from their border), and their pairing with the holes.
#include "core/transfer/align.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <queue>
#include <string>
#include <unordered_map>

#include "core/mesh/topology.hpp"
#include "core/transfer/detail.hpp"
#include "core/util/error.hpp"

namespace graft::transfer {

// The region's faces, their pieces and each patch's rings are found in one pass over shared
// per-vertex marks, marked below.
// NOLINTNEXTLINE(readability-function-size): see above.
std::vector<Patch> extract_patches(const Mesh& target, const std::vector<int>& region, int min_faces) {
  const TriMesh& tri = target.tri();
  if (region.empty())
    throw InputError(target.origin + ": the target region is empty (no part of it matches the selection)");
  std::vector<char> inside(tri.n_vertices(), 0);
  for (int v : region) {
    if (v < 0 || v >= target.num_vertices()) {
      throw InputError(target.origin + ": region vertex " + std::to_string(v) + " does not exist");
    }
    inside[v] = 1;
  }
  // The faces with every vertex in the region: found from the region's vertices.
  std::vector<char> in(tri.n_faces(), 0);
  std::vector<int> members;
  for (int v : region) {
    for (auto fh : tri.vf_range(TriMesh::VertexHandle(v))) {
      if (in[fh.idx()]) continue;
      bool all = true;
      for (auto h : detail::halfedges_of(tri, fh.idx())) all = all && inside[tri.to_vertex_handle(h).idx()];
      if (all) {
        in[fh.idx()] = 1;
        members.push_back(fh.idx());
      }
    }
  }
  detail::clean_face_set(target, in, members, /*grow=*/false);
  std::vector<Patch> patches;
  for (auto& faces : detail::face_components(target, members)) {
    if (static_cast<int>(faces.size()) < min_faces) continue;
    Patch p;
    p.target = &target;
    // Vertices numbered by first use, edges by first use as OpenMesh's add_face creates them
    // (what sub_mesh would build): the loop starts where boundary_loops on that mesh starts.
    detail::Scratch local(tri.n_vertices()), edge_no(tri.n_edges()), mine(tri.n_faces());
    for (int f : faces) mine.set(f, 1);
    std::vector<std::pair<int, int>> rim;  // (patch boundary halfedge index, target halfedge inside)
    int edges = 0;
    for (int f : faces) {
      // t: the face's vertices in face_vertices order, the to-vertices of hs; the halfedge out of
      // t[i] is hs[i + 1].
      const auto hs = detail::halfedges_of(tri, f);
      Tri t{};
      for (int k = 0; k < 3; ++k) {
        const int v = tri.to_vertex_handle(hs[k]).idx();
        if (local[v] < 0) {
          local.set(v, static_cast<int>(p.source.size()));
          p.source.push_back(v);
        }
        t[k] = v;
      }
      for (int i = 0; i < 3; ++i) {
        const TriMesh::HalfedgeHandle h = hs[(i + 1) % 3];
        const int e = tri.edge_handle(h).idx();
        if (edge_no[e] >= 0) continue;
        edge_no.set(e, edges++);
        const auto g = tri.opposite_face_handle(h);
        if (!g.is_valid() || mine[g.idx()] < 0) rim.emplace_back(2 * edge_no[e] + 1, h.idx());
      }
      p.tris.push_back({local[t[0]], local[t[1]], local[t[2]]});
      double a;
      Vec3 c;
      detail::triangle_area_centroid(tri, t, a, c);
      p.area += a;
      p.centroid += a * c;
    }
    p.faces = faces;
    std::sort(rim.begin(), rim.end());
    // The next boundary halfedge after the one opposite h: the patch halfedge into from(h) whose
    // opposite leaves the patch.
    auto next_rim = [&](TriMesh::HalfedgeHandle h) -> TriMesh::HalfedgeHandle {
      const auto v = tri.from_vertex_handle(h);
      for (auto g : tri.vih_range(v)) {
        const auto fg = tri.face_handle(g), fo = tri.opposite_face_handle(g);
        if (fg.is_valid() && mine[fg.idx()] >= 0 && (!fo.is_valid() || mine[fo.idx()] < 0)) return g;
      }
      return TriMesh::HalfedgeHandle();
    };
    std::vector<std::vector<int>> loops;
    {
      std::unordered_map<int, char> seen;
      for (const auto& [ph, start] : rim) {
        if (seen.count(start)) continue;
        std::vector<int> loop;
        auto h = TriMesh::HalfedgeHandle(start);
        do {
          seen.emplace(h.idx(), 1);
          loop.push_back(local[tri.to_vertex_handle(h).idx()]);  // from() of the boundary halfedge
          h = next_rim(h);
        } while (h.is_valid() && h.idx() != start && !seen.count(h.idx()));
        loops.push_back(std::move(loop));
      }
    }
    if (loops.empty()) {
      throw InputError(target.origin + ": the target region covers a whole closed component (" +
                       std::to_string(faces.size()) + " faces); it has no rim to attach");
    }
    if (loops.size() > 1) {
      // A region touching an open border of the target: keep the longest loop as the rim only if
      // the others are the target's own borders, which cannot be sewn; refuse instead.
      throw InputError(target.origin + ": a component of the target region has " + std::to_string(loops.size()) +
                       " boundary loops (it touches an open border or is not a disk)");
    }
    p.loop = std::move(loops[0]);
    // Rings: BFS over the patch's edges. Each face lists the edge from each corner to the next:
    // an inner edge is listed both ways (the two faces run along it opposite ways), a boundary
    // edge one way only, which the BFS does not need (both its ends are on the loop, ring 0).
    p.ring.assign(p.source.size(), -1);
    {
      std::vector<int> first(p.source.size() + 1, 0), adj;
      for (const Tri& t : p.tris) {
        for (int v : t) ++first[v + 1];
      }
      for (std::size_t v = 0; v < p.source.size(); ++v) first[v + 1] += first[v];
      adj.resize(first.back());
      std::vector<int> fill(first.begin(), first.end() - 1);
      for (const Tri& t : p.tris) {
        for (int k = 0; k < 3; ++k) adj[fill[t[k]]++] = t[(k + 1) % 3];
      }
      std::vector<int> queue;
      for (int v : p.loop) {
        p.ring[v] = 0;
        queue.push_back(v);
      }
      for (std::size_t head = 0; head < queue.size(); ++head) {
        const int v = queue[head];
        for (int k = first[v]; k < first[v + 1]; ++k) {
          const int w = adj[k];
          if (p.ring[w] >= 0) continue;
          p.ring[w] = p.ring[v] + 1;
          queue.push_back(w);
        }
      }
    }
    if (p.area > 0) p.centroid /= p.area;
    patches.push_back(std::move(p));
  }
  if (patches.empty()) {
    throw InputError(target.origin + ": the target region holds no usable piece (at least " +
                     std::to_string(min_faces) + " faces forming a disk)");
  }
  return patches;
}

Mesh patch_mesh(const Patch& patch) { return detail::sub_mesh(*patch.target, patch.faces, nullptr); }

namespace {

// Area-weighted mean descriptor row over vertices (each column over its finite entries; NaN
// where none is finite).
Eigen::VectorXd mean_row(const Eigen::MatrixXd& d, const std::vector<std::pair<int, double>>& weighted) {
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(d.cols()), total = Eigen::VectorXd::Zero(d.cols());
  // Column by column (the matrix is column-major: a column is contiguous), each column's terms
  // summed in the order of `weighted`.
  for (Eigen::Index c = 0; c < d.cols(); ++c) {
    const double* column = d.col(c).data();
    double s = 0.0, t = 0.0;
    for (const auto& [v, w] : weighted) {
      if (std::isfinite(column[v])) {
        s += w * column[v];
        t += w;
      }
    }
    sum[c] = s;
    total[c] = t;
  }
  for (Eigen::Index c = 0; c < d.cols(); ++c) sum[c] = total[c] > 0 ? sum[c] / total[c] : std::nan("");
  return sum;
}

double finite_distance(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  double s = 0.0;
  for (Eigen::Index c = 0; c < a.size() && c < b.size(); ++c) {
    if (std::isfinite(a[c]) && std::isfinite(b[c])) s += (a[c] - b[c]) * (a[c] - b[c]);
  }
  return std::sqrt(s);
}

}  // namespace

std::vector<int> pair_patches(const Cut& cut, const std::vector<Patch>& patches, const Features& input,
                              const Features& target) {
  const int nh = static_cast<int>(cut.holes.size()), np = static_cast<int>(patches.size());
  if (np < nh) {
    throw InputError("the target region has " + std::to_string(np) + " usable piece(s) for " + std::to_string(nh) +
                     " hole(s) in the selection; each hole needs a piece of its own (paint fewer pieces, or give a "
                     "region with one piece per painted piece)");
  }
  // Position: centroids after the global coarse translate + scale (area ratio).
  double area_s = 0, area_r = 0;
  Vec3 cs = Vec3::Zero(), cr = Vec3::Zero();
  for (const auto& h : cut.holes) {
    area_s += h.area;
    cs += h.area * h.centroid;
  }
  for (const auto& p : patches) {
    area_r += p.area;
    cr += p.area * p.centroid;
  }
  cs /= std::max(area_s, 1e-300);
  cr /= std::max(area_r, 1e-300);
  const double scale = std::sqrt(area_s / std::max(area_r, 1e-300));
  // Meaning: the mean descriptor of each removed part and each patch.
  const TriMesh& it = cut.input->tri();
  std::vector<Eigen::VectorXd> hole_mean, patch_mean;
  for (const auto& h : cut.holes) {
    std::vector<std::pair<int, double>> weighted;
    for (int f : h.faces) {
      const double a = it.calc_face_area(TriMesh::FaceHandle(f)) / 3.0;
      for (auto vh : it.fv_range(TriMesh::FaceHandle(f))) weighted.push_back({vh.idx(), a});
    }
    hole_mean.push_back(mean_row(*input.descriptor, weighted));
  }
  for (const auto& p : patches) {
    const TriMesh& pt = p.target->tri();
    std::vector<std::pair<int, double>> weighted;
    for (int f : p.faces) {
      const double a = pt.calc_face_area(TriMesh::FaceHandle(f)) / 3.0;
      for (auto vh : pt.fv_range(TriMesh::FaceHandle(f))) weighted.push_back({vh.idx(), a});
    }
    patch_mean.push_back(mean_row(*target.descriptor, weighted));
  }
  Eigen::MatrixXd meaning(nh, np), place(nh, np);
  for (int h = 0; h < nh; ++h) {
    for (int p = 0; p < np; ++p) {
      meaning(h, p) = finite_distance(hole_mean[h], patch_mean[p]);
      place(h, p) = (cs + scale * (patches[p].centroid - cr) - cut.holes[h].centroid).norm();
    }
  }
  // Both terms in units of their own mean, so that neither's scale decides: meaning tells a front
  // leg from a hind one, place the left from the right (their descriptors mirror each other).
  const double mm = std::max(meaning.mean(), 1e-300), pm = std::max(place.mean(), 1e-300);
  const Eigen::MatrixXd cost = meaning / mm + place / pm;
  std::vector<int> of_hole(nh, -1);
  if (nh <= 8 && np <= 8) {
    // Exact: every injective hole -> patch map (at most 8!/0! = 40,320).
    std::vector<int> perm(np);
    std::iota(perm.begin(), perm.end(), 0);
    double best = std::numeric_limits<double>::infinity();
    do {
      double c = 0.0;
      for (int h = 0; h < nh; ++h) c += cost(h, perm[h]);
      if (c < best - 1e-12) {
        best = c;
        of_hole.assign(perm.begin(), perm.begin() + nh);
      }
    } while (std::next_permutation(perm.begin(), perm.end()));
  } else {
    // Greedy by increasing cost, one patch per hole.
    std::vector<std::pair<double, std::pair<int, int>>> pairs;
    for (int h = 0; h < nh; ++h) {
      for (int p = 0; p < np; ++p) pairs.push_back({cost(h, p), {h, p}});
    }
    std::sort(pairs.begin(), pairs.end());
    std::vector<char> used(np, 0);
    for (const auto& [c, hp] : pairs) {
      if (of_hole[hp.first] < 0 && !used[hp.second]) {
        of_hole[hp.first] = hp.second;
        used[hp.second] = 1;
      }
    }
  }
  return of_hole;
}

}  // namespace graft::transfer
