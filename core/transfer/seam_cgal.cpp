#include "core/transfer/seam_cgal.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Orthogonal_k_neighbor_search.h>
#include <CGAL/Polygon_mesh_processing/fair.h>
#include <CGAL/Polygon_mesh_processing/remesh.h>
#include <CGAL/Polygon_mesh_processing/repair_self_intersections.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Search_traits_3.h>
#include <CGAL/Search_traits_adapter.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/box_intersection_d.h>
#include <CGAL/property_map.h>

#include <algorithm>
#include <chrono>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <string>

#include "core/mesh/mesh.hpp"
#include "core/util/error.hpp"

namespace graft::transfer {

namespace {
using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using SurfaceMesh = CGAL::Surface_mesh<Kernel::Point_3>;
using FaceIndex = SurfaceMesh::Face_index;
using VertexIndex = SurfaceMesh::Vertex_index;
namespace PMP = CGAL::Polygon_mesh_processing;

SurfaceMesh to_cgal(const Surface& s) {
  SurfaceMesh sm;
  sm.reserve(s.num_vertices(), 3 * s.num_faces() / 2, s.num_faces());
  for (const Vec3& p : s.vertices) sm.add_vertex(Kernel::Point_3(p.x(), p.y(), p.z()));
  for (int f = 0; f < s.num_faces(); ++f) {
    const Tri& t = s.faces[f];
    if (sm.add_face(VertexIndex(t[0]), VertexIndex(t[1]), VertexIndex(t[2])) == SurfaceMesh::null_face()) {
      throw InputError("seam re-meshing: face " + std::to_string(f) + " makes the fused mesh non-manifold");
    }
  }
  return sm;
}

Vec3 centroid(const SurfaceMesh& sm, FaceIndex f) {
  Vec3 c = Vec3::Zero();
  for (VertexIndex v : sm.vertices_around_face(sm.halfedge(f))) {
    const auto& p = sm.point(v);
    c += Vec3(p.x(), p.y(), p.z());
  }
  return c / 3.0;
}
// The label of the old face whose centroid is nearest to a point: a kd-tree (CGAL's spatial
// searching) over the old centroids, since a wide band asks once per new face.
class NearestSeamLabel {
 public:
  NearestSeamLabel(const std::vector<Vec3>& centroids, const std::vector<int>& labels) {
    std::vector<Entry> entries;
    entries.reserve(centroids.size());
    for (std::size_t k = 0; k < centroids.size(); ++k) {
      const Vec3& c = centroids[k];
      entries.emplace_back(Kernel::Point_3(c.x(), c.y(), c.z()), labels[k]);
    }
    tree_.insert(entries.begin(), entries.end());
    tree_.build();
  }
  bool empty() const { return tree_.empty(); }
  // kNone when there are no old faces.
  int operator()(const Vec3& c) const {
    if (tree_.empty()) return Labels::kNone;
    const Search search(tree_, Kernel::Point_3(c.x(), c.y(), c.z()), 1);
    return search.begin()->first.second;
  }

 private:
  using Entry = std::pair<Kernel::Point_3, int>;
  using EntryPoint = CGAL::First_of_pair_property_map<Entry>;
  using Traits = CGAL::Search_traits_adapter<Entry, EntryPoint, CGAL::Search_traits_3<Kernel>>;
  using Distance = CGAL::Distance_adapter<Entry, EntryPoint, CGAL::Euclidean_distance<CGAL::Search_traits_3<Kernel>>>;
  using Search = CGAL::Orthogonal_k_neighbor_search<Traits, Distance>;
  Search::Tree tree_;
};
}  // namespace

// The local re-meshing and its fallback (marked below) share the local surface, the patch map and
// the labels carried back; CGAL's calls are a few lines each.
// NOLINTNEXTLINE(readability-function-size): see above.
int remesh_seam(Surface& surface, std::vector<int>& face_label, const std::vector<char>& band,
                const SeamRemeshOptions& options, std::vector<char>* band_out, std::vector<int>* origin_out) {
  // Only the band and the ring of faces around it go to CGAL: the band is re-meshed, the ring
  // absorbs the splits of the band's border edges, the rest of the surface is not touched.
  const int nv = surface.num_vertices(), nf = surface.num_faces();
  std::vector<char> band_vertex(nv, 0);
  for (int f = 0; f < nf; ++f) {
    if (band[f]) {
      for (int v : surface.faces[f]) band_vertex[v] = 1;
    }
  }
  std::vector<char> local_face(nf, 0);
  bool any_band = false;
  for (int f = 0; f < nf; ++f) {
    const Tri& t = surface.faces[f];
    local_face[f] = band[f] || band_vertex[t[0]] || band_vertex[t[1]] || band_vertex[t[2]];
    any_band = any_band || band[f];
  }
  if (!any_band) {
    if (band_out) band_out->assign(nf, 0);
    if (origin_out) {
      origin_out->resize(nf);
      std::iota(origin_out->begin(), origin_out->end(), 0);
    }
    return 0;
  }
  SurfaceMesh sm;
  constexpr int kUnset = -2;  // Labels::kNone is -1
  std::vector<FaceIndex> faces;
  std::vector<Vec3> band_centroid, ring_centroid;
  std::vector<int> band_label, ring_label;
  auto orig = sm.add_property_map<VertexIndex, int>("v:orig", -1).first;
  auto patch = sm.add_property_map<FaceIndex, int>("f:patch", 0).first;
  auto label = sm.add_property_map<FaceIndex, int>("f:label", kUnset).first;
  // The local faces may pinch a vertex on their outer border, which CGAL can refuse: then the
  // whole surface goes to CGAL, as a fallback.
  auto build = [&]() {
    sm.clear_without_removing_property_maps();
    faces.clear();
    band_centroid.clear();
    ring_centroid.clear();
    band_label.clear();
    ring_label.clear();
    std::vector<int> to_local(nv, -1);
    for (int f = 0; f < nf; ++f) {
      if (!local_face[f]) continue;
      VertexIndex vi[3];
      for (int k = 0; k < 3; ++k) {
        const int v = surface.faces[f][k];
        if (to_local[v] < 0) {
          const Vec3& p = surface.vertices[v];
          const VertexIndex nvh = sm.add_vertex(Kernel::Point_3(p.x(), p.y(), p.z()));
          orig[nvh] = v;
          to_local[v] = static_cast<int>(nvh.idx());
        }
        vi[k] = VertexIndex(to_local[v]);
      }
      const FaceIndex fh = sm.add_face(vi[0], vi[1], vi[2]);
      if (fh == SurfaceMesh::null_face()) return f;
      label[fh] = face_label[f];
      patch[fh] = 0;
      const Vec3 c = centroid(sm, fh);
      if (band[f]) {
        patch[fh] = 1;
        faces.push_back(fh);
        band_centroid.push_back(c);
        band_label.push_back(face_label[f]);
      } else {
        ring_centroid.push_back(c);
        ring_label.push_back(face_label[f]);
      }
    }
    return -1;
  };
  if (build() >= 0) {
    std::fill(local_face.begin(), local_face.end(), 1);
    if (const int f = build(); f >= 0) {
      throw InputError("seam re-meshing: face " + std::to_string(f) + " makes the fused mesh non-manifold");
    }
  }
  // The patch map keeps the band's border in place and tells which faces are the band's after
  // the re-meshing (CGAL gives new faces their neighbour's patch id).
  try {
    PMP::isotropic_remeshing(faces, options.edge_length, sm,
                             CGAL::parameters::number_of_iterations(options.iterations).face_patch_map(patch));
  } catch (const std::out_of_range& e) {
    // CGAL's remesher looks up a patch pair it never stored on some tangled bands: a band it
    // cannot re-mesh, reported like other unusable seams (the swap then tries other settings).
    throw InputError(std::string("seam re-meshing: CGAL's isotropic remeshing failed on this band (") + e.what() + ")");
  }
  int faired = 0;
  if (options.fair) {
    std::vector<VertexIndex> inner;
    for (VertexIndex v : sm.vertices()) {
      if (sm.is_removed(v) || sm.is_border(v)) continue;
      bool all = true, any = false;
      for (FaceIndex f : sm.faces_around_target(sm.halfedge(v))) {
        if (f == SurfaceMesh::null_face()) continue;
        any = true;
        all = all && patch[f] == 1;
      }
      if (any && all) inner.push_back(v);
    }
    if (!inner.empty() && PMP::fair(sm, inner)) faired = static_cast<int>(inner.size());
  }
  // New faces take the label of the nearest old face of their own kind: inside the band a band
  // face, beside split border edges a ring face. fuse() then merges stray label patches.
  const NearestSeamLabel band_search(band_centroid, band_label), ring_search(ring_centroid, ring_label);
  for (FaceIndex f : sm.faces()) {
    if (patch[f] != 1 && label[f] != kUnset) continue;
    const Vec3 c = centroid(sm, f);
    label[f] = patch[f] == 1 || ring_search.empty() ? band_search(c) : ring_search(c);
  }
  sm.collect_garbage();
  // Reassemble: the untouched faces in their order, then the local ones; old vertices keep
  // their index (moved ones take their new position), new ones are appended, and vertices the
  // re-meshing collapsed away are compacted out.
  std::vector<Vec3> vertices = surface.vertices;
  std::vector<int> of_local(sm.number_of_vertices(), -1);
  for (VertexIndex v : sm.vertices()) {
    const auto& p = sm.point(v);
    int g = orig[v];
    if (g < 0) {
      g = static_cast<int>(vertices.size());
      vertices.emplace_back(p.x(), p.y(), p.z());
    } else {
      vertices[g] = Vec3(p.x(), p.y(), p.z());
    }
    of_local[v.idx()] = g;
  }
  std::vector<Tri> out_faces;
  std::vector<int> out_labels;
  std::vector<char> out_band;
  std::vector<int> out_origin;
  out_faces.reserve(nf + sm.number_of_faces());
  for (int f = 0; f < nf; ++f) {
    if (local_face[f]) continue;
    out_faces.push_back(surface.faces[f]);
    out_labels.push_back(face_label[f]);
    out_band.push_back(0);
    out_origin.push_back(f);
  }
  for (FaceIndex f : sm.faces()) {
    Tri t{};
    int k = 0;
    for (VertexIndex v : sm.vertices_around_face(sm.halfedge(f))) t[k++] = of_local[v.idx()];
    out_faces.push_back(t);
    out_labels.push_back(label[f]);
    out_band.push_back(patch[f] == 1);
    out_origin.push_back(-1);
  }
  std::vector<int> remap(vertices.size(), -1);
  for (const Tri& t : out_faces) {
    for (int v : t) remap[v] = 0;
  }
  Surface out;
  out.vertices.reserve(vertices.size());
  for (std::size_t v = 0; v < vertices.size(); ++v) {
    if (remap[v] < 0) continue;
    remap[v] = static_cast<int>(out.vertices.size());
    out.vertices.push_back(vertices[v]);
  }
  for (Tri& t : out_faces) {
    for (int& v : t) v = remap[v];
  }
  out.faces = std::move(out_faces);
  surface = std::move(out);
  face_label = std::move(out_labels);
  if (band_out) *band_out = std::move(out_band);
  if (origin_out) *origin_out = std::move(out_origin);
  return faired;
}

namespace {
constexpr int kRepairSteps = 3;        // growth steps of the repaired neighbourhoods (CGAL's default: 7)
constexpr int kRepairBudgetMs = 1500;  // no new repair step after this
}  // namespace

void repair_self_intersections(Surface& surface, std::vector<int>& face_label, std::vector<char>& band,
                               std::vector<char>& changed, std::vector<int>& tag, const std::vector<char>& around) {
  SurfaceMesh sm = to_cgal(surface);
  constexpr int kUnset = -2;  // Labels::kNone is -1
  auto label = sm.add_property_map<FaceIndex, int>("f:label", kUnset).first;
  auto in_band = sm.add_property_map<FaceIndex, char>("f:band", 1).first;  // new faces: band, changed
  auto is_changed = sm.add_property_map<FaceIndex, char>("f:changed", 1).first;
  auto tag_of = sm.add_property_map<FaceIndex, int>("f:tag", -1).first;
  // Where each old vertex was: a tagged face keeps its tag only while its vertices stay put.
  auto was = sm.add_property_map<VertexIndex, Kernel::Point_3>("v:was").first;
  for (VertexIndex v : sm.vertices()) was[v] = sm.point(v);
  std::vector<FaceIndex> range;
  std::vector<Vec3> old_centroid;
  std::vector<int> old_label;
  for (int f = 0; f < surface.num_faces(); ++f) {
    const FaceIndex fi(f);
    label[fi] = face_label[f];
    in_band[fi] = band[f];
    is_changed[fi] = changed[f];
    if (!tag.empty()) tag_of[fi] = tag[f];
    if (around[f]) range.push_back(fi);
    if (changed[f]) {
      old_centroid.push_back(centroid(sm, fi));
      old_label.push_back(face_label[f]);
    }
  }
  // Bounded: a few growth steps, and no new step once the time budget is spent (a tangle of
  // hundreds of crossings can keep CGAL's smoothing busy for minutes; such a result is refused).
  struct Deadline : PMP::experimental::Remove_self_intersection_default_visitor<SurfaceMesh> {
    std::chrono::steady_clock::time_point end;
    bool stop() const { return std::chrono::steady_clock::now() > end; }
  };
  Deadline deadline;
  deadline.end = std::chrono::steady_clock::now() + std::chrono::milliseconds(kRepairBudgetMs);
  PMP::experimental::remove_self_intersections(
      range, sm, CGAL::parameters::preserve_genus(true).number_of_iterations(kRepairSteps).visitor(deadline));
  const NearestSeamLabel old_search(old_centroid, old_label);
  for (FaceIndex f : sm.faces()) {
    if (label[f] != kUnset) continue;
    label[f] = old_search(centroid(sm, f));
  }
  sm.collect_garbage();
  Surface out;
  out.vertices.reserve(sm.number_of_vertices());
  for (VertexIndex v : sm.vertices()) {
    const auto& p = sm.point(v);
    out.vertices.emplace_back(p.x(), p.y(), p.z());
  }
  face_label.clear();
  band.clear();
  changed.clear();
  const bool tagged = !tag.empty();
  tag.clear();
  for (FaceIndex f : sm.faces()) {
    Tri t{};
    int k = 0;
    for (VertexIndex v : sm.vertices_around_face(sm.halfedge(f))) t[k++] = static_cast<int>(v.idx());
    out.faces.push_back(t);
    face_label.push_back(label[f]);
    band.push_back(in_band[f]);
    // A face whose vertex the repair's smoothing moved is changed, whatever it was.
    bool still = true;
    for (VertexIndex v : sm.vertices_around_face(sm.halfedge(f))) still = still && sm.point(v) == was[v];
    changed.push_back(is_changed[f] || !still);
    if (tagged) tag.push_back(still ? tag_of[f] : -1);
  }
  surface = std::move(out);
}

int count_self_intersections(const Surface& surface) {
  return static_cast<int>(self_intersecting_pairs(surface).size());
}

std::vector<std::pair<int, int>> self_intersecting_pairs(const Surface& surface) {
  const SurfaceMesh sm = to_cgal(surface);
  std::vector<std::pair<FaceIndex, FaceIndex>> pairs;
  PMP::self_intersections(sm.faces(), sm, std::back_inserter(pairs));
  std::vector<std::pair<int, int>> out;
  out.reserve(pairs.size());
  for (const auto& [a, b] : pairs) out.emplace_back(static_cast<int>(a.idx()), static_cast<int>(b.idx()));
  return out;
}

int count_self_intersections(const Surface& surface, const std::vector<char>& changed, std::vector<int>* faces) {
  return count_self_intersections(surface, changed, {}, faces);
}

namespace {
// The pair test of PMP::self_intersections (internal::do_faces_intersect), on vertex indices:
// faces sharing an edge intersect only when they fold onto each other (coplanar, the third
// vertices on the same side of the edge), faces sharing a vertex when the edge of one opposite
// that vertex meets the other, other faces when the triangles meet.
bool seam_faces_cross(const Surface& surface, const std::vector<Kernel::Point_3>& pts, int a, int b) {
  using Point = Kernel::Point_3;
  const Tri& ta = surface.faces[a];
  const Tri& tb = surface.faces[b];
  int shared_a[3], shared_b[3], n = 0;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      if (ta[i] == tb[j] && n < 3) {
        shared_a[n] = i;
        shared_b[n] = j;
        ++n;
      }
    }
  }
  if (n >= 2) {  // a shared edge (p, q); r, s the third vertices
    const int i0 = shared_a[0], i1 = shared_a[1], j0 = shared_b[0], j1 = shared_b[1];
    const int r = ta[3 - i0 - i1], s = tb[3 - j0 - j1];
    const Point &p = pts[ta[i0]], &q = pts[ta[i1]];
    return CGAL::coplanar(p, q, pts[r], pts[s]) && CGAL::coplanar_orientation(p, q, pts[r], pts[s]) == CGAL::POSITIVE;
  }
  const Kernel::Triangle_3 t1(pts[ta[0]], pts[ta[1]], pts[ta[2]]), t2(pts[tb[0]], pts[tb[1]], pts[tb[2]]);
  if (n == 1) {  // a shared vertex: the opposite edges against the other triangle
    const int i = shared_a[0], j = shared_b[0];
    const Kernel::Segment_3 s1(pts[ta[(i + 1) % 3]], pts[ta[(i + 2) % 3]]);
    const Kernel::Segment_3 s2(pts[tb[(j + 1) % 3]], pts[tb[(j + 2) % 3]]);
    return CGAL::do_intersect(t1, s2) || CGAL::do_intersect(t2, s1);
  }
  return CGAL::do_intersect(t1, t2);
}
}  // namespace

int count_self_intersections(const Surface& surface, const std::vector<char>& changed, const std::vector<int>& group,
                             std::vector<int>* faces) {
  if (faces) faces->clear();
  using Point = Kernel::Point_3;
  const int nf = surface.num_faces();
  auto group_of = [&](int f) { return group.empty() ? -1 : group[f]; };
  std::vector<Point> pts;
  pts.reserve(surface.vertices.size());
  for (const Vec3& p : surface.vertices) pts.emplace_back(p.x(), p.y(), p.z());
  using Box = CGAL::Box_intersection_d::Box_with_info_d<double, 3, int, CGAL::Box_intersection_d::ID_FROM_BOX_ADDRESS>;
  // Boxes of the non-degenerate faces, in face order.
  std::vector<Box> boxes;
  boxes.reserve(nf);
  int count = 0;
  int groups = 0;
  for (int f = 0; f < nf; ++f) {
    const Tri& t = surface.faces[f];
    const Point &p = pts[t[0]], &q = pts[t[1]], &r = pts[t[2]];
    if (changed[f]) groups = std::max(groups, group_of(f) + 1);
    if (CGAL::collinear(p, q, r)) {  // CGAL reports a degenerate face as the pair (f, f), boxes it not
      if (changed[f] && group_of(f) < 0) {
        ++count;
        if (faces) faces->push_back(f);
      }
      continue;
    }
    boxes.emplace_back(p.bbox() + q.bbox() + r.bbox(), f);
  }
  auto finish = [&] {
    if (faces) {
      std::sort(faces->begin(), faces->end());
      faces->erase(std::unique(faces->begin(), faces->end()), faces->end());
    }
    return count;
  };
  auto test = [&](int fa, int fb) {
    if (seam_faces_cross(surface, pts, fa, fb)) {
      ++count;
      if (faces) {
        faces->push_back(fa);
        faces->push_back(fb);
      }
    }
  };
  // Boxes by pointer (their id is their address, which sorting would change otherwise).
  // First the changed faces outside every group against all faces: a pair of two such faces is
  // met twice (once from each) and counted from the lower index.
  std::vector<const Box*> mine, other;
  auto free_changed = [&](int f) { return changed[f] && group_of(f) < 0; };
  for (const Box& b : boxes) {
    if (free_changed(b.info())) mine.push_back(&b);
  }
  if (!mine.empty()) {
    for (const Box& b : boxes) other.push_back(&b);
    auto callback = [&](const Box* a, const Box* b) {
      const int fa = a->info(), fb = b->info();
      if (fa == fb || (free_changed(fb) && fb < fa)) return;
      test(fa, fb);
    };
    // Closed boxes (faces touching at a point are tested), CGAL's default cutoff: on the bench's
    // cases it ran fewer instructions than PMP's cutoff of 2000.
    CGAL::box_intersection_d(mine.begin(), mine.end(), other.begin(), other.end(), callback, std::ptrdiff_t(10),
                             CGAL::Box_intersection_d::CLOSED);
  }
  // Then each group's faces against the unchanged faces and the later groups' faces whose boxes
  // meet the group's bounding box: never against their own group (those pairs are not asked
  // for), nor against the free changed faces (met above).
  for (int g = 0; g < groups; ++g) {
    mine.clear();
    CGAL::Bbox_3 extent;
    for (const Box& b : boxes) {
      const int f = b.info();
      if (changed[f] && group_of(f) == g) {
        mine.push_back(&b);
        extent += b.bbox();
      }
    }
    if (mine.empty()) continue;
    other.clear();
    for (const Box& b : boxes) {
      const int f = b.info();
      const bool candidate = !changed[f] || group_of(f) > g;
      if (candidate && CGAL::do_overlap(extent, b.bbox())) other.push_back(&b);
    }
    if (other.empty()) continue;
    auto callback = [&](const Box* a, const Box* b) { test(a->info(), b->info()); };
    CGAL::box_intersection_d(mine.begin(), mine.end(), other.begin(), other.end(), callback, std::ptrdiff_t(10),
                             CGAL::Box_intersection_d::CLOSED);
  }
  return finish();
}

}  // namespace graft::transfer
