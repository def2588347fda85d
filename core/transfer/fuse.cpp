// The fusion in its order (METHOD §4): the kept part, then per part its disk, the two sides of the
// seam and their soft ICP, the part and its bridge joined in; the seam band re-meshed and repaired
// (seam_band.cpp); the result's labels and seam measures.
#include "core/transfer/fuse.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <string>

#include "core/mesh/topology.hpp"
#include "core/transfer/detail.hpp"
#include "core/transfer/seam_band.hpp"
#include "core/transfer/snap.hpp"
#include "core/util/timing.hpp"

namespace graft::transfer {

namespace {

// Label patches (faces joined across edges with equal labels) lying wholly in the seam band,
// while their label has a patch reaching outside it (or a larger one), take the label their
// border shares most edges with: the band's labels continue the two sides' instead of speckling.
void merge_stray_labels(const Mesh& mesh, std::vector<int>& label, const std::vector<char>& band) {
  const TriMesh& tri = mesh.tri();
  const int nf = mesh.num_faces();
  for (int round = 0; round < 8; ++round) {
    std::vector<int> parent(nf);
    std::iota(parent.begin(), parent.end(), 0);
    auto root = [&](int x) {
      while (parent[x] != x) x = parent[x] = parent[parent[x]];
      return x;
    };
    for (auto eh : tri.edges()) {
      const auto f0 = tri.face_handle(tri.halfedge_handle(eh, 0));
      const auto f1 = tri.face_handle(tri.halfedge_handle(eh, 1));
      if (!f0.is_valid() || !f1.is_valid() || label[f0.idx()] != label[f1.idx()]) continue;
      parent[root(f0.idx())] = root(f1.idx());
    }
    std::vector<int> size(nf, 0);
    std::vector<char> outside(nf, 0);
    for (int f = 0; f < nf; ++f) {
      const int r = root(f);
      ++size[r];
      outside[r] |= !band[f];
    }
    // Per label: does a patch reach outside the band; the largest patch.
    std::map<int, std::pair<bool, int>> best;  // label -> (has outside patch, largest size)
    for (int f = 0; f < nf; ++f) {
      if (root(f) != f) continue;
      auto& b = best[label[f]];
      b.first = b.first || outside[f];
      b.second = std::max(b.second, size[f]);
    }
    std::vector<char> stray(nf, 0);
    bool any = false;
    for (int f = 0; f < nf; ++f) {
      if (root(f) != f || outside[f]) continue;
      const auto& b = best[label[f]];
      if (b.first || size[f] < b.second) stray[f] = any = 1;
    }
    if (!any) return;
    // Votes across each stray patch's border.
    std::map<int, std::map<int, int>> votes;  // root -> label -> shared edges
    for (auto eh : tri.edges()) {
      const auto f0 = tri.face_handle(tri.halfedge_handle(eh, 0));
      const auto f1 = tri.face_handle(tri.halfedge_handle(eh, 1));
      if (!f0.is_valid() || !f1.is_valid() || label[f0.idx()] == label[f1.idx()]) continue;
      const int r0 = root(f0.idx()), r1 = root(f1.idx());
      if (stray[r0]) ++votes[r0][label[f1.idx()]];
      if (stray[r1]) ++votes[r1][label[f0.idx()]];
    }
    std::map<int, int> to;
    for (const auto& [r, v] : votes) {
      int arg = label[r], most = -1;
      for (const auto& [l, n] : v) {
        if (n > most) {
          most = n;
          arg = l;
        }
      }
      to[r] = arg;
    }
    bool changed = false;
    for (int f = 0; f < nf; ++f) {
      const auto it = to.find(root(f));
      if (it != to.end() && label[f] != it->second) {
        label[f] = it->second;
        changed = true;
      }
    }
    if (!changed) return;
  }
}

// METHOD §5's seam smoothness: dihedral angles (between face normals) across the edges of the
// seam band, beside the rest of the surface's mean for comparison.
void measure_seam(const Mesh& mesh, const std::vector<char>& band, Fused& result) {
  const TriMesh& tri = mesh.tri();
  double seam_sum = 0.0, rest_sum = 0.0, seam_max = 0.0;
  int seam_n = 0, rest_n = 0;
  for (auto eh : tri.edges()) {
    const auto f0 = tri.face_handle(tri.halfedge_handle(eh, 0));
    const auto f1 = tri.face_handle(tri.halfedge_handle(eh, 1));
    if (!f0.is_valid() || !f1.is_valid()) continue;
    const auto n0 = tri.calc_face_normal(f0), n1 = tri.calc_face_normal(f1);
    const double deg = std::acos(std::clamp(OpenMesh::dot(n0, n1), -1.0, 1.0)) * 180.0 / M_PI;
    if (band[f0.idx()] || band[f1.idx()]) {
      seam_sum += deg;
      seam_max = std::max(seam_max, deg);
      ++seam_n;
    } else {
      rest_sum += deg;
      ++rest_n;
    }
  }
  result.seam_max_dihedral_deg = seam_max;
  result.seam_mean_dihedral_deg = seam_n > 0 ? seam_sum / seam_n : 0.0;
  result.mean_dihedral_deg = rest_n > 0 ? rest_sum / rest_n : 0.0;
}

// The kept part of the cut, not built as a mesh: its faces, edges and vertices come from the
// input, numbered as a copy of the input with the removed faces deleted and collected would be.
// Its positions move with the soft ICP of every seam.
struct KeptPart {
  KeptPart(const Cut& cut, const Features& input) : kn(detail::kept_numbering(cut)) {
    const TriMesh& st = cut.input->tri();
    const int n_kept = static_cast<int>(cut.source.size());
    pos.resize(n_kept);
    for (int v = 0; v < n_kept; ++v) pos[v] = input.position[cut.source[v]];
    for (int e : kn.edges) edge += st.calc_edge_length(TriMesh::EdgeHandle(e));
    if (!kn.edges.empty()) edge /= static_cast<double>(kn.edges.size());
    side.pos = &pos;
    side.features = &input;
    side.feature = cut.source;
    for (int v = 0; v < n_kept; ++v) side.normal.push_back(input.normal[cut.source[v]]);
  }
  KeptPart(const KeptPart&) = delete;  // `side` points at `pos`
  KeptPart& operator=(const KeptPart&) = delete;

  detail::KeptNumbering kn;
  std::vector<Vec3> pos;
  double edge = 0.0;  // mean edge length
  detail::SnapSide side;
};

// The label of `name` in the result: the input's names, then the donor's that the input lacks.
int result_label(Labels& labels, const std::string& name) {
  for (std::size_t k = 0; k < labels.names.size(); ++k) {
    if (label_key(labels.names[k]) == label_key(name)) return static_cast<int>(k);
  }
  labels.names.push_back(name);
  return static_cast<int>(labels.names.size()) - 1;
}

// The joined surface's first part: the kept faces with the input's labels.
void join_kept(const Cut& cut, const KeptPart& kept, detail::Joined& joined) {
  const Mesh& source_mesh = *cut.input;
  const TriMesh& st = source_mesh.tri();
  joined.labels.names = source_mesh.label_names();
  Surface& out = joined.surface;
  out.vertices = kept.pos;  // replaced after the snapping
  for (int f : kept.kn.faces) {
    Tri t{};
    int k = 0;
    for (auto vh : st.fv_range(TriMesh::FaceHandle(f))) t[k++] = kept.kn.vertex[vh.idx()];
    out.faces.push_back(t);
    joined.labels.face.push_back(source_mesh.has_labels() ? source_mesh.face_label(f) : Labels::kNone);
  }
  joined.bridge_face.assign(out.faces.size(), 0);
  joined.kept_faces = static_cast<int>(kept.kn.faces.size());
}

// The patch inside the chosen ring as its own mesh: what fills the hole (the rings outside overlay
// the input).
struct PartDisk {
  Mesh patch;                           // the whole patch as a mesh
  Mesh disk;                            // the part of it that fills the hole
  std::vector<int> source;              // disk vertex -> patch vertex
  std::vector<std::vector<int>> loops;  // the disk's boundary loops (one)
};
// Where the ring `ring` does not give a disk, the whole patch, and `ring` becomes 0.
PartDisk part_disk(const Patch& patch, int& ring) {
  PartDisk d;
  // The patch as a mesh (alignment works on its arrays; it is built here).
  d.patch = patch_mesh(patch);
  const Mesh& patch_surface = d.patch;
  std::vector<char> inner(patch_surface.num_faces(), 0);
  for (auto fh : patch_surface.tri().faces()) {
    bool all = true;
    for (auto vh : patch_surface.tri().fv_range(fh)) all = all && patch.ring[vh.idx()] >= ring;
    inner[fh.idx()] = all;
  }
  detail::clean_face_set(patch_surface, inner, false);
  auto comps = detail::face_components(patch_surface, inner);
  std::vector<int> keep_faces;
  for (const auto& c : comps) {
    if (c.size() > keep_faces.size()) keep_faces = c;
  }
  if (!keep_faces.empty()) {
    d.disk = detail::sub_mesh(patch_surface, keep_faces, &d.source);
    d.loops = boundary_loops(d.disk);
  }
  if (d.loops.size() != 1) {  // the ring did not give a disk: use the whole patch
    keep_faces.resize(patch_surface.num_faces());
    for (int f = 0; f < patch_surface.num_faces(); ++f) keep_faces[f] = f;
    d.disk = detail::sub_mesh(patch_surface, keep_faces, &d.source);
    d.loops = boundary_loops(d.disk);
    ring = 0;
  }
  return d;
}

// The patch side of the seam, in patch-vertex indices, its positions (`pos`) aligned into the
// input's frame; `in_disk` marks the disk's vertices. Returns how far the overlap (the patch
// past the disk) reaches from the seam, input units.
double patch_side(const PartDisk& d, const Patch& patch, const Features& target, const Similarity& tr,
                  std::vector<Vec3>& pos, detail::SnapSide& side, std::vector<char>& in_disk) {
  const int n = d.patch.num_vertices();
  pos.resize(n);
  side.pos = &pos;
  side.features = &target;
  side.feature = patch.source;
  for (int u = 0; u < n; ++u) {
    pos[u] = tr.apply(target.position[patch.source[u]]);
    side.normal.push_back(tr.rotation * target.normal[patch.source[u]]);
  }
  for (int v : d.loops[0]) side.loop.push_back(d.source[v]);
  in_disk.assign(n, 0);
  for (int u : d.source) in_disk[u] = 1;
  detail::edge_dijkstra(d.patch, side.loop, side.dist, side.nearest, std::numeric_limits<double>::infinity());
  side.is_overlap.assign(n, 0);
  double overlap_width = 0.0;
  for (int u = 0; u < n; ++u) {
    side.dist[u] *= tr.scale;
    if (!in_disk[u]) {
      side.is_overlap[u] = 1;
      side.overlap.push_back(u);
      overlap_width = std::max(overlap_width, side.dist[u]);
    }
  }
  return overlap_width;
}

// The kept side's band for one seam: the vertices within `width` of the hole's loop (the others
// are outside this seam's reach).
void kept_band(const Cut& cut, KeptPart& kept, const std::vector<int>& loop, double width) {
  detail::SnapSide& side = kept.side;
  const int n_kept = static_cast<int>(cut.source.size());
  side.loop = loop;
  detail::kept_dijkstra(cut, kept.kn, side.loop, side.dist, side.nearest, width);
  side.is_overlap.assign(n_kept, 0);
  side.band.clear();
  for (int v = 0; v < n_kept; ++v) {
    if (side.dist[v] <= width) {
      side.band.push_back(v);
    } else {
      side.nearest[v] = -1;
    }
  }
}

std::vector<Vec3> points_of(const std::vector<Vec3>& pos, const std::vector<int>& loop) {
  std::vector<Vec3> pts;
  for (int v : loop) pts.push_back(pos[v]);
  return pts;
}

// The mean distance of the hole's loop from its centre (at least 1e-12).
double loop_radius(const std::vector<Vec3>& hole_pts) {
  Vec3 center = Vec3::Zero();
  for (const auto& p : hole_pts) center += p;
  center /= static_cast<double>(hole_pts.size());
  double radius = 0.0;
  for (const auto& p : hole_pts) radius += (p - center).norm();
  return std::max(radius / static_cast<double>(hole_pts.size()), 1e-12);
}

// SeamReport::direction_deg: rim centre (in the input) to the removed part's centroid against rim
// centre to the new part's centroid (its disk at `pos`).
double part_direction_deg(const Cut& cut, const Features& input, const Hole& hole, const PartDisk& d,
                          const std::vector<Vec3>& pos) {
  Vec3 rim = Vec3::Zero();
  for (int v : hole.loop) rim += input.position[cut.source[v]];
  rim /= static_cast<double>(hole.loop.size());
  double area = 0.0;
  Vec3 centroid = Vec3::Zero();
  for (auto fh : d.disk.tri().faces()) {
    Vec3 p[3];
    int k = 0;
    for (auto vh : d.disk.tri().fv_range(fh)) p[k++] = pos[d.source[vh.idx()]];
    const double a = 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).norm();
    area += a;
    centroid += a * (p[0] + p[1] + p[2]) / 3.0;
  }
  if (area > 0) centroid /= area;
  const Vec3 was = hole.centroid - rim, now = centroid - rim;
  const double len = was.norm() * now.norm();
  return len > 0 ? std::acos(std::clamp(was.dot(now) / len, -1.0, 1.0)) * 180.0 / M_PI : 0.0;
}

Vec3 vector_area(const std::vector<Vec3>& pts) {
  Vec3 a = Vec3::Zero();
  for (std::size_t k = 0; k < pts.size(); ++k) a += pts[k].cross(pts[(k + 1) % pts.size()]);
  return a;
}

// Appends part `pi`'s disk (its vertices numbered after the joined surface's, their positions
// filled in after the snapping) and the bridge from the hole's loop to it. `pos`: the patch's
// positions now, `rigid_pos` where the alignment put them, `loop` the disk's loop in patch
// vertices. Returns the bridge's face count.
int append_part(const KeptPart& kept, const Hole& hole, const PartDisk& d, const std::vector<Vec3>& pos,
                const std::vector<Vec3>& rigid_pos, const std::vector<int>& loop, int pi, detail::Joined& joined) {
  Surface& out = joined.surface;
  const int offset = static_cast<int>(out.vertices.size());
  out.vertices.resize(offset + d.source.size());  // filled after the snapping
  // The two loops bound one surface only if they run opposite ways; a target oriented the other
  // way round (faces inward) is flipped here.
  const bool flip = vector_area(points_of(kept.pos, kept.side.loop)).dot(vector_area(points_of(pos, loop))) > 0;
  const TriMesh& pt = d.disk.tri();
  int seam_label = Labels::kNone;
  joined.rigid.resize(out.faces.size(), -1);
  for (auto fh : pt.faces()) {
    Tri t{};
    int k = 0;
    bool rigid = true;
    for (auto vh : pt.fv_range(fh)) {
      t[k++] = offset + vh.idx();
      const int u = d.source[vh.idx()];
      rigid = rigid && pos[u] == rigid_pos[u];
    }
    if (flip) std::swap(t[1], t[2]);
    out.faces.push_back(t);
    joined.rigid.push_back(rigid ? joined.part_face_offset.back() + fh.idx() : -1);
    const int l = d.disk.has_labels() ? d.disk.face_label(fh.idx()) : Labels::kNone;
    const int mapped = l == Labels::kNone ? Labels::kNone : result_label(joined.labels, d.disk.label_names()[l]);
    joined.labels.face.push_back(mapped);
    joined.bridge_face.push_back(0);
    if (seam_label == Labels::kNone) seam_label = mapped;
  }
  std::vector<int> b;
  for (int v : d.loops[0]) b.push_back(offset + v);
  if (flip) std::reverse(b.begin(), b.end());
  // Positions for the bridge choice: the kept part's and this patch's current ones.
  std::vector<Vec3> tmp(out.vertices.size());
  for (std::size_t v = 0; v < kept.pos.size(); ++v) tmp[v] = kept.pos[v];
  for (std::size_t k = 0; k < d.source.size(); ++k) tmp[offset + k] = pos[d.source[k]];
  const auto strip = bridge_loops(hole.loop, b, tmp);
  for (const Tri& t : strip) {
    out.faces.push_back(t);
    joined.labels.face.push_back(seam_label);
    joined.bridge_face.push_back(1);
    joined.bridge_seam.resize(out.faces.size(), -1);
    joined.bridge_seam.back() = pi;
  }
  joined.part_face_offset.push_back(joined.part_face_offset.back() + d.disk.num_faces());
  return static_cast<int>(strip.size());
}

// One part joined in: its disk, the two sides of its seam and their soft ICP, then the disk and
// its bridge appended. `pos`: the patch's positions (aligned, then snapped); `disk_vertices`: the
// patch vertices of the disk, in the order of their result vertices.
SeamReport join_part(const Cut& cut, const Features& input, const Features& target, const Part& part, int pi,
                     const FuseOptions& o, KeptPart& kept, detail::Joined& joined, std::vector<Vec3>& pos,
                     std::vector<int>& disk_vertices) {
  const Hole& hole = cut.holes.at(part.hole);
  SeamReport report;
  report.hole = part.hole;
  report.ring = part.alignment.ring;
  report.loop_vertices = static_cast<int>(hole.loop.size());
  const PartDisk d = part_disk(*part.patch, report.ring);
  joined.new_parts.push_back(d.disk.to_surface());
  detail::SnapSide pside;
  std::vector<char> in_disk;
  const double overlap_width = patch_side(d, *part.patch, target, part.alignment.transform, pos, pside, in_disk);
  const std::vector<Vec3> rigid_pos = pos;
  const double radius = loop_radius(points_of(kept.pos, hole.loop));
  const double edge = kept.edge;
  const double width = o.band > 0 ? o.band : std::clamp(overlap_width, 3.0 * edge, std::max(3.0 * edge, radius));
  report.band_width = width;
  kept_band(cut, kept, hole.loop, width);
  for (int u = 0; u < d.patch.num_vertices(); ++u) {
    if (in_disk[u] && pside.dist[u] <= width) pside.band.push_back(u);
  }
  report.gap_before = detail::loop_gap(points_of(kept.pos, kept.side.loop), points_of(pos, pside.loop));
  detail::soft_icp(pside, kept.side, o.weights, o.iterations, o.elasticity, o.window, width, edge, radius);
  report.max_gap = detail::loop_gap(points_of(kept.pos, kept.side.loop), points_of(pos, pside.loop));
  report.direction_deg = part_direction_deg(cut, input, hole, d, pos);
  disk_vertices = d.source;
  report.bridge_faces = append_part(kept, hole, d, pos, rigid_pos, pside.loop, pi, joined);
  return report;
}

}  // namespace

Fused fuse(const Cut& cut, const Features& input, const Features& target, const std::vector<Part>& parts,
           const FuseOptions& o) {
  Fused result;
  auto t_step = std::chrono::steady_clock::now();
  KeptPart kept(cut, input);
  detail::Joined joined;
  join_kept(cut, kept, joined);
  std::vector<std::vector<Vec3>> part_pos(parts.size());
  std::vector<std::vector<int>> disk_vertices(parts.size());
  for (std::size_t pi = 0; pi < parts.size(); ++pi) {
    result.seams.push_back(join_part(cut, input, target, parts[pi], static_cast<int>(pi), o, kept, joined, part_pos[pi],
                                     disk_vertices[pi]));
  }
  // Final positions: the kept part as snapped, then each patch's.
  std::vector<Vec3>& vertices = joined.surface.vertices;
  std::copy(kept.pos.begin(), kept.pos.end(), vertices.begin());
  std::size_t offset = kept.pos.size();
  for (std::size_t pi = 0; pi < parts.size(); ++pi) {
    for (int u : disk_vertices[pi]) vertices[offset++] = part_pos[pi][u];
  }
  result.timings.join_ms = ms_since(t_step);

  std::vector<char> seam_face = joined.bridge_face;
  joined.rigid.resize(joined.surface.faces.size(), -1);
  detail::fix_seam_band(cut, input, o, kept.edge, joined, seam_face, result);

  t_step = std::chrono::steady_clock::now();
  Mesh mesh = Mesh::from_surface(joined.surface, "fused mesh");
  if (!joined.labels.names.empty()) {
    merge_stray_labels(mesh, joined.labels.face, seam_face);
    mesh.set_labels(joined.labels);
  }
  measure_seam(mesh, seam_face, result);
  result.mesh = std::move(mesh);
  result.timings.finish_ms = ms_since(t_step);
  return result;
}

}  // namespace graft::transfer
