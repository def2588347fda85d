// The fusion's seam band: the re-meshing attempts (the band widened where the result folds), the
// count of the crossings the fusion made, and their local repair.
#include "core/transfer/seam_band.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <functional>
#include <limits>
#include <unordered_map>
#include <utility>

#include "core/mesh/adjacency.hpp"
#include "core/transfer/seam_cgal.hpp"
#include "core/util/error.hpp"
#include "core/util/timing.hpp"

namespace graft::transfer::detail {

namespace {

constexpr int kRepairRings = 6;  // rings of faces around the crossing faces that CGAL's repair checks
// This many crossing pairs or fewer are repaired before the band is widened; it is widened only
// when that repair does not leave the surface clean (a wider band can fold anew).
constexpr int kRepairBeforeWidening = 8;
// What CGAL's repair leaves is re-meshed with these many rings of faces around the crossing faces
// (the smaller first).
constexpr std::array<int, 2> kCrossingRemeshRings{2, 4};

// A face by its corners' positions, from the corner whose position is least (coordinates in
// order), so that a face keeps its key when the vertices and faces are renumbered.
using FaceCorners = std::array<double, 9>;
FaceCorners corners_of(const Surface& s, std::size_t f) {
  const Tri& t = s.faces[f];
  auto less = [&](int a, int b) {
    const Vec3 &p = s.vertices[a], &q = s.vertices[b];
    return std::lexicographical_compare(p.data(), p.data() + 3, q.data(), q.data() + 3);
  };
  int first = 0;
  for (int k = 1; k < 3; ++k) {
    if (less(t[k], t[first])) first = k;
  }
  FaceCorners c{};
  for (int k = 0; k < 3; ++k) {
    const Vec3& p = s.vertices[t[(first + k) % 3]];
    for (int d = 0; d < 3; ++d) c[3 * k + d] = p[d];
  }
  return c;
}
struct FaceCornersHash {
  std::size_t operator()(const FaceCorners& c) const {
    std::size_t h = 0;
    for (double x : c) h = h * 1000003u ^ std::hash<double>()(x);
    return h;
  }
};

// What the re-meshing attempts and the repair share: the surface being made clean (the joined
// one, re-meshed), per face what the count of crossings needs, and the donor's own crossings.
// A surface a repair step made on a copy, with the per-face data that goes with it, and what the
// count found on it.
struct BandCandidate {
  Surface surface;
  std::vector<int> labels, rigid;
  std::vector<char> band, changed;
  std::vector<int> crossing;  // faces of the crossing pairs left
  int left = 0, donor = 0;    // crossing pairs left, of them the donor's own
};

// Adds the time from its making to its end to `to` (a repair step's several exits).
struct BandRepairTimer {
  std::chrono::steady_clock::time_point t0 = std::chrono::steady_clock::now();
  double& to;
  ~BandRepairTimer() { to += ms_since(t0); }
};

struct BandState {
  const FuseOptions& o;
  Joined& joined;
  std::vector<char>& seam_face;  // the band of the result (re-meshed, or the bridge)
  Fused& result;
  std::vector<char> changed_faces;  // faces the fusion made or moved (after the re-meshing)
  std::vector<int> rigid_faces;     // per face: Joined::rigid's id where it still is that face, else -1
  std::vector<int> crossing_faces;  // faces of the crossing pairs of the last count
  std::vector<std::vector<std::pair<int, int>>> donor_pairs;  // per part, found when first needed

  // The part a rigid face belongs to: the count leaves out pairs within one part's rigid faces.
  std::vector<int> groups_of(const std::vector<int>& rigid) const {
    const std::vector<int>& part_face_offset = joined.part_face_offset;
    std::vector<int> group(rigid.size(), -1);
    for (std::size_t f = 0; f < rigid.size(); ++f) {
      if (rigid[f] < 0) continue;
      group[f] = static_cast<int>(std::upper_bound(part_face_offset.begin(), part_face_offset.end(), rigid[f]) -
                                  part_face_offset.begin()) -
                 1;
    }
    return group;
  }
  // The donor's own crossings (fingers that touch, a tail through a leg) come with the part. The
  // count leaves out the pairs of faces one part carries rigidly (they cross where the donor's
  // do), so of the donor's pairs only those with a face no longer carried rigidly are among the
  // counted ones.
  int donor_outside_groups(const std::vector<int>& rigid) {
    const std::vector<int>& part_face_offset = joined.part_face_offset;
    if (donor_pairs.empty()) {
      for (const Surface& s : joined.new_parts) donor_pairs.push_back(self_intersecting_pairs(s));
    }
    std::vector<char> present(part_face_offset.back(), 0);
    for (int id : rigid) {
      if (id >= 0) present[id] = 1;
    }
    int n = 0;
    for (std::size_t pi = 0; pi < donor_pairs.size(); ++pi) {
      for (const auto& [a, b] : donor_pairs[pi]) {
        n += !(present[part_face_offset[pi] + a] && present[part_face_offset[pi] + b]);
      }
    }
    return n;
  }
  // The candidate becomes the result.
  void take(BandCandidate&& c) {
    result.repaired += result.self_intersections - c.left;
    result.self_intersections = c.left;
    result.donor_self_intersections = c.donor;
    joined.surface = std::move(c.surface);
    joined.labels.face = std::move(c.labels);
    rigid_faces = std::move(c.rigid);
    seam_face = std::move(c.band);
    changed_faces = std::move(c.changed);
    crossing_faces = std::move(c.crossing);
  }
  bool repair(const std::vector<int>& crossing, bool only_clean);
  bool remesh_crossings();
};

// The crossing faces and `rings` rings of faces around them.
std::vector<char> faces_around(const Surface& out, const std::vector<int>& crossing, int rings = kRepairRings) {
  const int nf = static_cast<int>(out.faces.size());
  std::vector<char> around(nf, 0);
  const Csr incident = vertex_faces(out.faces, static_cast<int>(out.vertices.size()));
  std::vector<int> frontier;
  for (int f : crossing) {
    if (!around[f]) frontier.push_back(f);
    around[f] = 1;
  }
  for (int r = 0; r < rings && !frontier.empty(); ++r) {
    std::vector<int> next;
    for (int f : frontier) {
      for (int v : out.faces[f]) {
        for (int g : incident[v]) {
          if (!around[g]) {
            around[g] = 1;
            next.push_back(g);
          }
        }
      }
    }
    frontier = std::move(next);
  }
  return around;
}

// Every crossing pair left after a repair that the count takes (one face changed) has a face the
// repair made or moved, or is a pair that crossed before and that the repair left as it was,
// with a changed face among the old crossing faces: counting the pairs of those faces finds all
// of them, and nothing else. Per face of `after`: to be counted.
std::vector<char> faces_to_recount(const Surface& before_repair, const std::vector<int>& crossing, const Surface& after,
                                   const std::vector<char>& changed) {
  std::vector<char> recount(after.faces.size(), 1);
  std::unordered_map<FaceCorners, char, FaceCornersHash> before;
  before.reserve(2 * before_repair.faces.size());
  std::vector<char> was_crossing(before_repair.faces.size(), 0);
  for (int f : crossing) was_crossing[f] = 1;
  for (std::size_t f = 0; f < before_repair.faces.size(); ++f) {
    before.emplace(corners_of(before_repair, f), was_crossing[f]);
  }
  for (std::size_t f = 0; f < after.faces.size(); ++f) {
    const auto it = before.find(corners_of(after, f));
    recount[f] = it == before.end() || (it->second && changed[f]);
  }
  return recount;
}

// The local repair of the crossings the fusion made (at most `repair_most`), on a copy: kept
// when it leaves fewer (with `only_clean`, only when it leaves none). CGAL looks for crossings
// among the crossing faces and a few rings around them (it re-checks its range at every step,
// so the whole changed surface there would cost more than the repair itself); the count
// afterwards covers every changed face. True when the result is clean.
bool BandState::repair(const std::vector<int>& crossing, bool only_clean) {
  if (!o.repair || result.self_intersections <= 0) return result.self_intersections == 0;
  result.donor_self_intersections = donor_outside_groups(rigid_faces);
  const int made = result.self_intersections - result.donor_self_intersections;
  if (made <= 0) return true;
  if (made > o.repair_most) return false;
  const BandRepairTimer timer{std::chrono::steady_clock::now(), result.timings.repair_ms};
  const Surface& out = joined.surface;
  const std::vector<char> around = faces_around(out, crossing);
  BandCandidate c{out, joined.labels.face, rigid_faces, seam_face, changed_faces, {}, 0, 0};
  try {
    repair_self_intersections(c.surface, c.labels, c.band, c.changed, c.rigid, around);
  } catch (const InputError&) {
    return false;  // the repair gave no manifold surface to count on: the fusion's result stays
  }
  const std::vector<char> recount = faces_to_recount(out, crossing, c.surface, c.changed);
  c.left = count_self_intersections(c.surface, recount, groups_of(c.rigid), &c.crossing);
  c.donor = c.left > 0 ? donor_outside_groups(c.rigid) : 0;
  if (c.left - c.donor >= made || (only_clean && c.left - c.donor > 0)) return false;
  const bool clean = c.left - c.donor <= 0;
  take(std::move(c));
  return clean;
}

// What the band and CGAL's repair left (at most `repair_most` pairs made): the crossing faces and
// a few rings around them re-meshed at the region's own mean edge length
// (PMP::isotropic_remeshing, the region's border kept), on a copy, kept when it leaves fewer
// crossings; with 2 rings, then 4 rings round what is left. CGAL's repair fills the faces it
// removes and keeps the fill only where it is clean; folds in a band of long thin faces (a funnel
// into a narrow leg) it leaves, and those the re-meshing evens out. True when the result is clean.
bool BandState::remesh_crossings() {
  if (!o.repair || !o.remesh_crossings || result.self_intersections <= 0) return result.self_intersections == 0;
  result.donor_self_intersections = donor_outside_groups(rigid_faces);
  int made = result.self_intersections - result.donor_self_intersections;
  if (made <= 0) return true;
  if (made > o.repair_most || crossing_faces.empty()) return false;
  const BandRepairTimer timer{std::chrono::steady_clock::now(), result.timings.repair_ms};
  for (int rings : kCrossingRemeshRings) {
    const Surface& out = joined.surface;
    const std::vector<char> region = faces_around(out, crossing_faces, rings);
    double length = 0.0;
    int edges = 0;
    for (std::size_t f = 0; f < out.faces.size(); ++f) {
      if (!region[f]) continue;
      const Tri& t = out.faces[f];
      for (int k = 0; k < 3; ++k) length += (out.vertices[t[k]] - out.vertices[t[(k + 1) % 3]]).norm();
      edges += 3;
    }
    BandCandidate c{out, joined.labels.face, {}, {}, {}, {}, 0, 0};
    std::vector<char> region_out;
    std::vector<int> origin;
    SeamRemeshOptions ro;
    ro.edge_length = length / std::max(edges, 1);
    ro.iterations = o.remesh_iterations;
    // Not faired: faired with its border fixed, a region in a funnel into a narrow leg bulged
    // through the leg (Octopus 127 <- 129's tries: 6 to 100 pairs left faired, 2 to 14 not).
    ro.fair = false;
    try {
      remesh_seam(c.surface, c.labels, region, ro, &region_out, &origin);
    } catch (const InputError&) {
      continue;  // a region CGAL cannot re-mesh: the wider one may do
    }
    // Faces the re-meshing did not touch keep what they were (their vertices did not move);
    // the rest is new: changed, in the band, not carried rigidly.
    const std::size_t nf = c.surface.faces.size();
    c.changed.assign(nf, 1), c.band.assign(nf, 1), c.rigid.assign(nf, -1);
    for (std::size_t f = 0; f < nf; ++f) {
      const int g = origin[f];
      if (g < 0) continue;
      c.changed[f] = changed_faces[g];
      c.band[f] = seam_face[g];
      c.rigid[f] = rigid_faces[g];
    }
    c.left = count_self_intersections(c.surface, c.changed, groups_of(c.rigid), &c.crossing);
    c.donor = c.left > 0 ? donor_outside_groups(c.rigid) : 0;
    if (c.left - c.donor >= made) continue;
    made = c.left - c.donor;
    take(std::move(c));
    if (made <= 0) return true;
  }
  return false;
}

// Vertex rings around the bridges, through faces, without building a mesh: grown on demand, each
// vertex with the seam whose bridge is fewest rings away.
class BridgeRings {
 public:
  BridgeRings(const Surface& out, const std::vector<char>& bridge_face, const std::vector<int>& bridge_seam)
      : out_(out), seam_of_(out.vertices.size(), -1), ring_of_(out.vertices.size(), -1) {
    const int nv = static_cast<int>(out.vertices.size());
    for (std::size_t f = 0; f < out.faces.size(); ++f) {
      if (!bridge_face[f]) continue;
      for (int v : out.faces[f]) {
        if (seam_of_[v] < 0) seeds_.push_back(v);
        seam_of_[v] = bridge_seam[f];
      }
    }
    std::sort(seeds_.begin(), seeds_.end());
    incident_ = vertex_faces(out.faces, nv);
    frontier_ = seeds_;
    for (int v : seeds_) ring_of_[v] = 0;
  }
  void grow_to(int rings) {
    for (; reached_ < rings; ++reached_) {
      std::vector<int> next;
      for (int v : frontier_) {
        for (int f : incident_[v]) {
          for (int w : out_.faces[f]) {
            if (ring_of_[w] < 0) {
              ring_of_[w] = reached_ + 1;
              seam_of_[w] = seam_of_[v];
              next.push_back(w);
            }
          }
        }
      }
      frontier_ = std::move(next);
    }
  }
  // Within the rings of its seam (after grow_to at least as far).
  bool near(int v, const std::vector<int>& seam_rings) const {
    return ring_of_[v] >= 0 && ring_of_[v] <= seam_rings[seam_of_[v]];
  }
  // The seam whose bridge vertex is nearest to `c` (-1: no bridge).
  int nearest_seam(const Vec3& c) const {
    double best = std::numeric_limits<double>::infinity();
    int seam = -1;
    for (int v : seeds_) {
      const double d = (out_.vertices[v] - c).squaredNorm();
      if (d < best) {
        best = d;
        seam = seam_of_[v];
      }
    }
    return seam;
  }

 private:
  const Surface& out_;  // the joined surface (the rings are its vertices')
  std::vector<int> seeds_, seam_of_, ring_of_, frontier_;
  Csr incident_;
  int reached_ = 0;
};

// The band of one attempt: each seam's bridge and the faces within its rings; `length` / `edges`:
// the band's edges other than the bridge's, for the target edge length.
std::vector<char> band_faces(const Surface& out, const std::vector<char>& bridge_face, const BridgeRings& rings,
                             const std::vector<int>& seam_rings, double& length, int& edges) {
  std::vector<char> band(out.faces.size(), 0);
  length = 0.0;
  edges = 0;
  for (std::size_t f = 0; f < out.faces.size(); ++f) {
    const Tri& t = out.faces[f];
    auto near = [&](int v) { return rings.near(v, seam_rings); };
    band[f] = bridge_face[f] || (near(t[0]) && near(t[1]) && near(t[2]));
    if (band[f] && !bridge_face[f]) {
      for (int k = 0; k < 3; ++k) length += (out.vertices[t[k]] - out.vertices[t[(k + 1) % 3]]).norm();
      edges += 3;
    }
  }
  return band;
}

// The faces of the joined surface that are input faces where they were (kept faces whose
// vertices the soft ICP did not move) are 0: the rest (patches, bridge, moved kept faces) is new.
std::vector<char> new_faces(const Cut& cut, const Features& input, const Surface& j, int kept_faces) {
  std::vector<char> is_new(j.faces.size(), 1);
  for (int f = 0; f < kept_faces; ++f) {
    const Tri& t = j.faces[f];
    bool same = true;
    for (int v : t) same = same && j.vertices[v] == input.position[cut.source[v]];
    is_new[f] = !same;
  }
  return is_new;
}

// Only pairs with a changed face are tested, each changed face against every face (a box
// intersection). A face is unchanged when it is an input face with its vertices where the input
// has them: two unchanged faces have the input's positions and share the vertices they share in
// the input (the kept numbering is one-to-one), so they intersect here if and only if they did
// in the input; nothing the fusion does, and no wider band, changes such a pair. So the count is
// every pair the fusion can have made, and the surface is free of intersections when this is 0
// and the input was (check_surface counts all pairs). A new part's face carried rigidly and left
// as it was by the re-meshing keeps its id. `origin`: per face of `out`, its face in the joined
// surface (-1: a face the re-meshing made).
void mark_changed(const Surface& out, const std::vector<int>& origin, const Surface& joined_surface,
                  const std::vector<int>& joined_rigid, const std::vector<char>& joined_new, std::vector<char>& changed,
                  std::vector<int>& rigid_faces) {
  changed.assign(out.faces.size(), 1);
  rigid_faces.assign(out.faces.size(), -1);
  for (std::size_t f = 0; f < out.faces.size(); ++f) {
    const int g = origin[f];
    if (g < 0 || (joined_new[g] && joined_rigid[g] < 0)) continue;
    bool same = true;
    for (int k = 0; k < 3; ++k) {
      same = same && out.vertices[out.faces[f][k]] == joined_surface.vertices[joined_surface.faces[g][k]];
    }
    if (!joined_new[g]) {
      changed[f] = !same;
    } else if (same) {
      rigid_faces[f] = joined_rigid[g];
    }
  }
}

// The band: each seam's bridge and `rings` rings on either side. A band too narrow to undo a
// fold (faces crossing near the seam) is widened, twice at most, from the un-remeshed surface;
// only the seams the crossings are near are widened, the others keep their band.
void remesh_attempts(BandState& s, const Cut& cut, const Features& input, double edge) {
  const FuseOptions& o = s.o;
  Fused& result = s.result;
  Joined& j = s.joined;
  Surface& out = j.surface;
  j.bridge_seam.resize(out.faces.size(), -1);
  // The un-remeshed surface every attempt starts from.
  const Surface joined_surface = out;
  const std::vector<int> joined_labels = j.labels.face;
  BridgeRings rings_of(joined_surface, j.bridge_face, j.bridge_seam);
  const std::vector<char> joined_new = new_faces(cut, input, joined_surface, j.kept_faces);
  const int parts = static_cast<int>(j.part_face_offset.size()) - 1;
  std::vector<int> origin;
  std::vector<int> seam_rings(parts, std::max(0, o.seam_rings));
  for (int attempt = 0;; ++attempt) {
    const int rings = seam_rings.empty() ? 0 : *std::max_element(seam_rings.begin(), seam_rings.end());
    out = joined_surface;
    j.labels.face = joined_labels;
    rings_of.grow_to(rings);
    double length = 0.0;
    int edges = 0;
    const std::vector<char> band = band_faces(out, j.bridge_face, rings_of, seam_rings, length, edges);
    SeamRemeshOptions ro;
    ro.edge_length = edges > 0 ? length / edges : edge;
    ro.iterations = o.remesh_iterations;
    ++result.timings.attempts;
    auto t_step = std::chrono::steady_clock::now();
    result.faired_vertices = remesh_seam(out, j.labels.face, band, ro, &s.seam_face, &origin);
    result.timings.remesh_ms += ms_since(t_step);
    result.seam_rings = rings;
    mark_changed(out, origin, joined_surface, j.rigid, joined_new, s.changed_faces, s.rigid_faces);
    t_step = std::chrono::steady_clock::now();
    std::vector<int> crossing;
    result.self_intersections = count_self_intersections(out, s.changed_faces, s.groups_of(s.rigid_faces), &crossing);
    result.timings.intersections_ms += ms_since(t_step);
    s.crossing_faces = crossing;
    if (attempt >= 2 || rings == 0 || result.self_intersections == 0) break;
    if (result.self_intersections <= kRepairBeforeWidening && s.repair(crossing, true)) break;
    // Each crossing face widens the seam whose bridge is nearest to it.
    std::vector<char> widen(parts, 0);
    for (int f : crossing) {
      Vec3 c = Vec3::Zero();
      for (int v : out.faces[f]) c += out.vertices[v] / 3.0;
      const int seam = rings_of.nearest_seam(c);
      if (seam >= 0) widen[seam] = 1;
    }
    for (int k = 0; k < parts; ++k) {
      if (widen[k]) seam_rings[k] *= 2;
    }
  }
}

}  // namespace

void fix_seam_band(const Cut& cut, const Features& input, const FuseOptions& options, double edge, Joined& joined,
                   std::vector<char>& seam_face, Fused& result) {
  BandState state{options, joined, seam_face, result, {}, {}, {}, {}};
  if (options.remesh) remesh_attempts(state, cut, input, edge);
  // What the widest band left: repaired locally (the faces around each crossing re-filled), and
  // what that leaves re-meshed round the crossings, then repaired again.
  if (result.self_intersections > 0 && !state.repair(state.crossing_faces, false)) {
    const int before = result.self_intersections;
    if (!state.remesh_crossings() && result.self_intersections < before) state.repair(state.crossing_faces, false);
  }
}

}  // namespace graft::transfer::detail
