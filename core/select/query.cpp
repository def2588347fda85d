#include "core/select/query.hpp"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cstring>
#include <cmath>
#include <limits>
#include <queue>
#include <utility>

#include "core/mesh/topology.hpp"
#include "core/select/extra_dims.hpp"
#include "core/semantic/descriptor_spectral.hpp"
#include "core/select/landmarks.hpp"
#include "core/select/view_scan.hpp"
#include "core/util/error.hpp"

namespace graft::select {

const char* to_string(AbsentLabel a) { return a == AbsentLabel::Skip ? "skip" : "far"; }

AbsentLabel parse_absent(const std::string& name) {
  if (name == "skip") return AbsentLabel::Skip;
  if (name == "far") return AbsentLabel::Far;
  throw InputError("unknown absent-label policy '" + name + "' (use far or skip)");
}

const char* to_string(Extent e) { return e == Extent::Share ? "share" : "ellipsoid"; }

Extent parse_extent(const std::string& name) {
  if (name == "share") return Extent::Share;
  if (name == "ellipsoid") return Extent::Ellipsoid;
  throw InputError("unknown answer extent '" + name + "' (use share or ellipsoid)");
}

namespace {
// A painted label counts as painted whole when this share of its faces' area is painted.
constexpr double kWholeLabel = 0.9;
}  // namespace

Painted painted_region(const Mesh& mesh, const Eigen::MatrixXd& descriptor, const std::vector<int>& selection,
                       bool with_placement) {
  if (selection.empty()) throw InputError("the selection is empty");
  if (descriptor.rows() != mesh.num_vertices()) {
    throw InputError("the descriptor has " + std::to_string(descriptor.rows()) + " rows, the mesh " +
                     std::to_string(mesh.num_vertices()) + " vertices");
  }
  Painted out;
  const std::vector<double> area = vertex_areas(mesh);
  double total = 0.0, selected = 0.0;
  for (double a : area) total += a;
  for (int v : selection) {
    if (v < 0 || v >= mesh.num_vertices())
      throw InputError("selected vertex " + std::to_string(v) + " is not on the mesh");
    selected += area[static_cast<std::size_t>(v)];
  }
  // A selection of isolated or degenerate vertices has no area; it still stands for a point.
  out.share = std::clamp(selected / std::max(total, 1e-300), 1e-9, 1.0);
  out.pieces = std::max<int>(1, static_cast<int>(connected_regions(mesh, selection).size()));
  // The labels it lies on: the labels of the painted faces (all three corners painted), by area.
  // d_l = 0 exactly on label l's own vertices, so a face lies on l when d_l is 0 at its three
  // corners (a border face has a corner inside the next label). A label counts when it holds a
  // fifth of the painted faces' area (a disk across the wrist lies on hand and forearm). A
  // selection with no whole face (a vertex, a line) counts its vertices instead.
  std::vector<char> in(static_cast<std::size_t>(mesh.num_vertices()), 0);
  for (int v : selection) in[static_cast<std::size_t>(v)] = 1;
  std::vector<double> on(static_cast<std::size_t>(descriptor.cols()), 0.0);
  std::vector<double> label_area(static_cast<std::size_t>(descriptor.cols()), 0.0);
  const TriMesh& tri = mesh.tri();
  double faces = 0.0;
  for (auto fh : tri.faces()) {
    int c[3], k = 0;
    bool painted = true;
    for (auto vh : tri.fv_range(fh)) {
      c[k++] = vh.idx();
      painted = painted && in[static_cast<std::size_t>(vh.idx())];
    }
    const double a = std::max(tri.calc_face_area(fh), 1e-300);
    for (int l = 0; l < descriptor.cols(); ++l) {
      if (descriptor(c[0], l) <= 0.0 && descriptor(c[1], l) <= 0.0 && descriptor(c[2], l) <= 0.0) {
        label_area[static_cast<std::size_t>(l)] += a;
        if (painted) on[static_cast<std::size_t>(l)] += a;
      }
    }
    if (painted) faces += a;
  }
  // Whole labels are judged by painted faces only: a selection of vertices covers no area.
  const bool by_faces = faces > 0.0;
  if (!by_faces) {
    for (int v : selection) {
      for (int l = 0; l < descriptor.cols(); ++l)
        on[static_cast<std::size_t>(l)] += descriptor(v, l) <= 0.0 ? 1.0 : 0.0;
      faces += 1.0;
    }
  }
  const double most = on.empty() ? 0.0 : *std::max_element(on.begin(), on.end());
  for (int l = 0; l < descriptor.cols(); ++l) {
    const double a = on[static_cast<std::size_t>(l)];
    if (a > 0.0 && (a >= 0.2 * faces || a == most)) out.labels.push_back(l);
  }
  for (int l = 0; l < descriptor.cols() && by_faces; ++l) {
    const double a = label_area[static_cast<std::size_t>(l)];
    if (a > 0.0 && on[static_cast<std::size_t>(l)] >= kWholeLabel * a) out.whole.push_back(l);
  }
  out.whole_labels = !out.labels.empty();
  for (int l : out.labels) {
    out.whole_labels = out.whole_labels && std::binary_search(out.whole.begin(), out.whole.end(), l);
  }
  if (!with_placement) return out;
  // Where it sits: its area centroid, the label holding most of it, that label's nearest part.
  PaintedPlacement& place = out.placement;
  Eigen::MatrixX3d x;
  place.frame = placement_frame(mesh, descriptor, static_cast<int>(descriptor.cols()), &x);
  double weight = 0.0;
  for (int v : selection) {
    place.at += area[static_cast<std::size_t>(v)] * x.row(v).transpose();
    weight += area[static_cast<std::size_t>(v)];
  }
  if (weight > 0.0) {
    place.at /= weight;
  } else {
    for (int v : selection) place.at += x.row(v).transpose() / static_cast<double>(selection.size());
  }
  place.radius = std::sqrt(out.share / 3.14159265358979323846);
  const auto top = std::max_element(on.begin(), on.end());
  if (top != on.end() && *top > 0.0) {
    place.label = static_cast<int>(top - on.begin());
    const auto& parts = place.frame.parts[static_cast<std::size_t>(place.label)];
    double nearest = std::numeric_limits<double>::infinity();
    for (std::size_t k = 0; k < parts.size(); ++k) {
      const double d = (parts[k].centroid - place.at).squaredNorm();
      if (d < nearest) {
        nearest = d;
        place.part = static_cast<int>(k);
      }
    }
  }
  place.valid = true;
  return out;
}

namespace {

// QueryIndex::Extra::Balls: per vertex, the area within edge distance rho over pi rho^2, by a
// Dijkstra cut off at rho from every vertex (the ball of rho = 0.1 sqrt(area) holds about 3% of
// the vertices, so a mesh costs n times that).
Eigen::MatrixXd query_ball_ratios(const Mesh& mesh, const std::vector<double>& area) {
  const TriMesh& tri = mesh.tri();
  const int n = mesh.num_vertices();
  double total = 0.0;
  for (double a : area) total += a;
  std::vector<int> offset(static_cast<std::size_t>(n) + 1, 0), next;
  std::vector<double> length;
  for (auto vh : tri.vertices()) {
    for (auto w : tri.vv_range(vh)) {
      next.push_back(w.idx());
      length.push_back((tri.point(w) - tri.point(vh)).norm());
    }
    offset[static_cast<std::size_t>(vh.idx()) + 1] = static_cast<int>(next.size());
  }
  Eigen::MatrixXd out(n, QueryIndex::kBallScales);
  const double kPi = 3.14159265358979323846;
  tbb::parallel_for(tbb::blocked_range<int>(0, n, 256), [&](const tbb::blocked_range<int>& range) {
    std::vector<double> dist(static_cast<std::size_t>(n), std::numeric_limits<double>::infinity());
    std::vector<int> touched;
    using Item = std::pair<double, int>;
    std::vector<Item> heap;
    for (int v = range.begin(); v < range.end(); ++v) {
      const double largest = QueryIndex::kBallRadii[QueryIndex::kBallScales - 1] * std::sqrt(total);
      double inside[QueryIndex::kBallScales] = {};
      heap.clear();
      heap.emplace_back(0.0, v);
      dist[v] = 0.0;
      touched.push_back(v);
      while (!heap.empty()) {
        std::pop_heap(heap.begin(), heap.end(), std::greater<Item>());
        const auto [d, u] = heap.back();
        heap.pop_back();
        if (d > dist[u]) continue;
        for (int i = 0; i < QueryIndex::kBallScales; ++i) {
          if (d < QueryIndex::kBallRadii[i] * std::sqrt(total)) inside[i] += area[static_cast<std::size_t>(u)];
        }
        for (int k = offset[u]; k < offset[u + 1]; ++k) {
          const int w = next[static_cast<std::size_t>(k)];
          const double nd = d + length[static_cast<std::size_t>(k)];
          if (nd >= largest || nd >= dist[w]) continue;
          if (!std::isfinite(dist[w])) touched.push_back(w);
          dist[w] = nd;
          heap.emplace_back(nd, w);
          std::push_heap(heap.begin(), heap.end(), std::greater<Item>());
        }
      }
      for (int i = 0; i < QueryIndex::kBallScales; ++i) {
        const double rho = QueryIndex::kBallRadii[i] * std::sqrt(total);
        out(v, i) = inside[i] / (kPi * rho * rho);
      }
      for (int u : touched) dist[static_cast<std::size_t>(u)] = std::numeric_limits<double>::infinity();
      touched.clear();
    }
  });
  return out;
}

// QueryIndex::Extra::Part: the parts are the connected pieces of the vertices that lie on one
// label only (d = 0 in that column alone); a border vertex, on two labels, joins the part of
// its first neighbour that has one, so every vertex is in a part.
Eigen::MatrixXd query_part_relative(const Mesh& mesh, const Eigen::MatrixXd& d) {
  const TriMesh& tri = mesh.tri();
  const long n = d.rows(), dims = d.cols();
  std::vector<int> own(static_cast<std::size_t>(n), -1);
  for (long v = 0; v < n; ++v) {
    int count = 0;
    for (long l = 0; l < dims; ++l) {
      if (d(v, l) <= 0.0) {
        own[static_cast<std::size_t>(v)] = static_cast<int>(l);
        ++count;
      }
    }
    if (count > 1) own[static_cast<std::size_t>(v)] = -1;
  }
  std::vector<int> part(static_cast<std::size_t>(n), -1);
  int parts = 0;
  std::vector<int> stack;
  for (long s = 0; s < n; ++s) {
    if (own[static_cast<std::size_t>(s)] < 0 || part[static_cast<std::size_t>(s)] >= 0) continue;
    part[static_cast<std::size_t>(s)] = parts;
    stack.push_back(static_cast<int>(s));
    while (!stack.empty()) {
      const int v = stack.back();
      stack.pop_back();
      for (auto w : tri.vv_range(tri.vertex_handle(static_cast<unsigned>(v)))) {
        const int u = w.idx();
        if (part[static_cast<std::size_t>(u)] < 0 &&
            own[static_cast<std::size_t>(u)] == own[static_cast<std::size_t>(s)]) {
          part[static_cast<std::size_t>(u)] = parts;
          stack.push_back(u);
        }
      }
    }
    ++parts;
  }
  for (long v = 0; v < n; ++v) {
    if (part[static_cast<std::size_t>(v)] >= 0) continue;
    for (auto w : tri.vv_range(tri.vertex_handle(static_cast<unsigned>(v)))) {
      if (own[static_cast<std::size_t>(w.idx())] >= 0 && part[static_cast<std::size_t>(w.idx())] >= 0) {
        part[static_cast<std::size_t>(v)] = part[static_cast<std::size_t>(w.idx())];
        break;
      }
    }
    if (part[static_cast<std::size_t>(v)] < 0) part[static_cast<std::size_t>(v)] = parts++;  // no labeled neighbour
  }
  Eigen::MatrixXd top = Eigen::MatrixXd::Zero(parts, dims);
  for (long v = 0; v < n; ++v) {
    for (long l = 0; l < dims; ++l) {
      const double x = d(v, l);
      if (std::isfinite(x))
        top(part[static_cast<std::size_t>(v)], l) = std::max(top(part[static_cast<std::size_t>(v)], l), x);
    }
  }
  Eigen::MatrixXd out = d;
  for (long v = 0; v < n; ++v) {
    for (long l = 0; l < dims; ++l) {
      const double t = top(part[static_cast<std::size_t>(v)], l);
      if (std::isfinite(out(v, l))) out(v, l) = t > 0.0 ? out(v, l) / t : 0.0;
    }
  }
  return out;
}

}  // namespace

int QueryIndex::extra_columns(Extra extra, int labels) {
  switch (extra) {
    case Extra::None:
    case Extra::Part:
      return 0;
    case Extra::Tips:
    case Extra::PartBoth:
      return labels;
    case Extra::Balls:
      return kBallScales;
    case Extra::Agd:
    case Extra::Midline:
      return 1;
    case Extra::Mirror:
      return 2;
    case Extra::TipsAgd:
    case Extra::TipsMidline:
      return labels + 1;
    case Extra::TipsMirror:
      return labels + 2;
    case Extra::Second:
      return labels;
    case Extra::TipsSecond:
      return 2 * labels;
    case Extra::Hks:
    case Extra::Wks:
      return semantic::SpectralOptions{}.scales;
    case Extra::TipsHks:
    case Extra::TipsWks:
      return labels + semantic::SpectralOptions{}.scales;
  }
  return 0;
}

// Every mesh's view is filled in one pass over the database, the columns in the order the scan
// reads them; the extra dimensions are a few lines each.
// NOLINTNEXTLINE(readability-function-size): see above.
QueryIndex::QueryIndex(const semantic::Database& db, semantic::Normalization normalization, AbsentLabel absent,
                       Extra extra)
    : db_(db), normalization_(normalization), absent_(absent), extra_(extra) {
  const auto& entries = db.entries();
  slot_of_entry_.assign(entries.size(), -1);
  for (std::size_t i = 0; i < entries.size(); ++i) {
    if (!entries[i].labeled()) continue;
    slot_of_entry_[i] = static_cast<int>(prepared_.size());
    prepared_.emplace_back();
    prepared_.back().entry = static_cast<int>(i);
  }
  tbb::parallel_for(std::size_t{0}, prepared_.size(), [&](std::size_t k) {
    Prepared& p = prepared_[k];
    const auto& e = entries[p.entry];
    p.descriptor = semantic::aligned_descriptor(*e.descriptor, db.label_space(), normalization);
    if (extra == Extra::Part) p.descriptor = query_part_relative(*e.mesh, p.descriptor);
    if (extra == Extra::PartBoth) {
      const Eigen::MatrixXd rel = query_part_relative(*e.mesh, p.descriptor);
      Eigen::MatrixXd both(p.descriptor.rows(), 2 * p.descriptor.cols());
      both << p.descriptor, rel;
      p.descriptor = std::move(both);
    }
    if (extra == Extra::Balls) {
      const Eigen::MatrixXd balls = query_ball_ratios(*e.mesh, graft::vertex_areas(*e.mesh));
      Eigen::MatrixXd both(p.descriptor.rows(), p.descriptor.cols() + balls.cols());
      both << p.descriptor, balls;
      p.descriptor = std::move(both);
    }
    const bool tips = extra == Extra::Tips || extra == Extra::TipsAgd || extra == Extra::TipsMirror ||
                      extra == Extra::TipsMidline || extra == Extra::TipsSecond || extra == Extra::TipsHks ||
                      extra == Extra::TipsWks;
    Eigen::MatrixXd label_free;
    if (extra == Extra::Agd || extra == Extra::TipsAgd) label_free = agd_column(*e.mesh);
    if (extra == Extra::Mirror || extra == Extra::TipsMirror) label_free = mirror_columns(*e.mesh);
    if (extra == Extra::Midline || extra == Extra::TipsMidline) label_free = midline_column(*e.mesh);
    if (extra == Extra::Second || extra == Extra::TipsSecond)
      label_free = second_part_columns(*e.mesh, db.label_space());
    if (extra == Extra::Hks || extra == Extra::TipsHks)
      label_free = semantic::spectral_signature(e.mesh->to_surface(), semantic::SpectralKind::Heat);
    if (extra == Extra::Wks || extra == Extra::TipsWks)
      label_free = semantic::spectral_signature(e.mesh->to_surface(), semantic::SpectralKind::Wave);
    if (tips) {
      const long labels = p.descriptor.cols();
      Eigen::MatrixXd tips =
          Eigen::MatrixXd::Constant(p.descriptor.rows(), labels, std::numeric_limits<double>::infinity());
      for (const auto& l : find_landmarks(*e.mesh)) {
        if (l.name.rfind("tip:", 0) != 0) continue;
        const auto it = std::lower_bound(db.label_space().begin(), db.label_space().end(), l.name.substr(4));
        if (it == db.label_space().end() || *it != l.name.substr(4)) continue;
        const std::vector<double> d = edge_distances(*e.mesh, l.vertices);
        double top = 0.0;
        for (double x : d) top = std::isfinite(x) ? std::max(top, x) : top;
        const long c = it - db.label_space().begin();
        for (long v = 0; v < tips.rows(); ++v) tips(v, c) = d[static_cast<std::size_t>(v)] / std::max(top, 1e-300);
      }
      Eigen::MatrixXd both(p.descriptor.rows(), 2 * labels);
      both << p.descriptor, tips;
      p.descriptor = std::move(both);
    }
    if (label_free.size() > 0) {
      Eigen::MatrixXd both(p.descriptor.rows(), p.descriptor.cols() + label_free.cols());
      both << p.descriptor, label_free;
      p.descriptor = std::move(both);
    }
    const int dims = static_cast<int>(p.descriptor.cols());
    const long n = p.descriptor.rows();
    double far = 0.0;
    MeshView& view = p.view;
    view.entry = p.entry;
    view.n = n;
    view.present.assign(dims, 0);
    for (int i = 0; i < dims; ++i) {
      for (long v = 0; v < n; ++v) {
        const double x = p.descriptor(v, i);
        if (!std::isfinite(x)) continue;
        view.present[i] = 1;
        far = std::max(far, x);
      }
    }
    if (far <= 0.0) far = 1.0;
    view.far = static_cast<float>(far);
    p.values = p.descriptor.cast<float>();
    constexpr long kBlock = semantic::kStoreClusterSize;
    view.clusters = (n + kBlock - 1) / kBlock;
    p.cluster_lo.assign(static_cast<std::size_t>(dims * view.clusters), std::numeric_limits<float>::infinity());
    p.cluster_hi.assign(static_cast<std::size_t>(dims * view.clusters), -std::numeric_limits<float>::infinity());
    view.lo.assign(dims, std::numeric_limits<double>::infinity());
    view.hi.assign(dims, -std::numeric_limits<double>::infinity());
    for (int i = 0; i < dims; ++i) {
      float* col = p.values.col(i).data();
      for (long v = 0; v < n; ++v) {
        if (!std::isfinite(col[v])) col[v] = static_cast<float>(far);
        view.lo[i] = std::min(view.lo[i], static_cast<double>(col[v]));
        view.hi[i] = std::max(view.hi[i], static_cast<double>(col[v]));
      }
      view.column.push_back(col);
    }
    p.cluster_vertices = semantic::descriptor_cluster_order(view.column, static_cast<int>(n));
    view.cluster_vertices = p.cluster_vertices.data();
    p.vertex_slot.resize(static_cast<std::size_t>(n));
    for (long k = 0; k < n; ++k)
      p.vertex_slot[static_cast<std::size_t>(p.cluster_vertices[static_cast<std::size_t>(k)])] = static_cast<int>(k);
    view.vertex_slot = p.vertex_slot.data();
    {
      Eigen::MatrixXf slotted(n, dims);
      for (int i = 0; i < dims; ++i) {
        for (long k = 0; k < n; ++k) slotted(k, i) = p.values(p.cluster_vertices[static_cast<std::size_t>(k)], i);
      }
      p.values = std::move(slotted);
      for (int i = 0; i < dims; ++i) view.column[static_cast<std::size_t>(i)] = p.values.col(i).data();
    }
    for (int i = 0; i < dims; ++i) {
      const float* col = view.column[static_cast<std::size_t>(i)];
      for (long k = 0; k < n; ++k) {
        const std::size_t c = static_cast<std::size_t>(i * view.clusters + k / kBlock);
        const float x = col[k];
        p.cluster_lo[c] = std::min(p.cluster_lo[c], x);
        p.cluster_hi[c] = std::max(p.cluster_hi[c], x);
      }
      view.cluster_lo.push_back(p.cluster_lo.data() + i * view.clusters);
      view.cluster_hi.push_back(p.cluster_hi.data() + i * view.clusters);
    }
    p.areas = graft::vertex_areas(*e.mesh);
    for (double a : p.areas) view.total_area += a;
    p.slot_areas.resize(p.areas.size());
    for (long k = 0; k < n; ++k)
      p.slot_areas[static_cast<std::size_t>(k)] =
          p.areas[static_cast<std::size_t>(p.cluster_vertices[static_cast<std::size_t>(k)])];
    view.areas = p.slot_areas.data();
    // Slot -> neighbouring slots, each list in OpenMesh's vv order (the store's layout).
    const TriMesh& tri = e.mesh->tri();
    p.adjacency_offset.assign(static_cast<std::size_t>(n) + 1, 0);
    p.adjacency.clear();
    for (long k = 0; k < n; ++k) {
      for (auto w : tri.vv_range(TriMesh::VertexHandle(p.cluster_vertices[static_cast<std::size_t>(k)]))) {
        p.adjacency.push_back(p.vertex_slot[static_cast<std::size_t>(w.idx())]);
      }
      p.adjacency_offset[static_cast<std::size_t>(k) + 1] = static_cast<int>(p.adjacency.size());
    }
    view.adjacency_offset = p.adjacency_offset.data();
    view.adjacency = p.adjacency.data();
    Eigen::MatrixX3d x;
    p.frame = select::placement_frame(*e.mesh, p.descriptor, static_cast<int>(db.label_space().size()), &x);
    p.position.resize(n, 3);
    for (long k = 0; k < n; ++k)
      p.position.row(k) = x.row(p.cluster_vertices[static_cast<std::size_t>(k)]).cast<float>();
    view.frame = &p.frame;
    for (int i = 0; i < 3; ++i) view.position[i] = p.position.col(i).data();
    p.position_lo.resize(3 * static_cast<std::size_t>(view.clusters));
    p.position_hi.resize(3 * static_cast<std::size_t>(view.clusters));
    semantic::position_boxes(view.position, static_cast<int>(n), p.position_lo.data(), p.position_hi.data());
    for (int i = 0; i < 3; ++i) {
      view.position_lo[i] = p.position_lo.data() + i * view.clusters;
      view.position_hi[i] = p.position_hi.data() + i * view.clusters;
    }
  });
}

const Eigen::MatrixXd& QueryIndex::descriptor(int entry) const {
  const int s = slot_of_entry_.at(entry);
  if (s < 0) throw InputError(db_.entries()[entry].path.string() + " has no labels, so no descriptor");
  return prepared_[s].descriptor;
}

const std::vector<double>& QueryIndex::vertex_areas(int entry) const {
  const int s = slot_of_entry_.at(entry);
  if (s < 0) throw InputError(db_.entries()[entry].path.string() + " has no labels");
  return prepared_[s].areas;
}

const PlacementFrame& QueryIndex::placement_frame(int entry) const {
  const int s = slot_of_entry_.at(entry);
  if (s < 0) throw InputError(db_.entries()[entry].path.string() + " has no labels");
  return prepared_[s].frame;
}

Eigen::Vector3d QueryIndex::normalized_position(int entry, int v) const {
  const int s = slot_of_entry_.at(entry);
  if (s < 0) throw InputError(db_.entries()[entry].path.string() + " has no labels");
  const Prepared& p = prepared_[s];
  return p.position.row(p.vertex_slot.at(static_cast<std::size_t>(v))).transpose().cast<double>();
}

double QueryIndex::total_area(int entry) const {
  const int s = slot_of_entry_.at(entry);
  if (s < 0) throw InputError(db_.entries()[entry].path.string() + " has no labels");
  return prepared_[s].view.total_area;
}

std::vector<Hit> rank_hits(const std::vector<MeshResult>& results, const QueryIndex& index, double painted_share,
                           int skip) {
  return rank_hits(
      results, [&](int entry) { return index.total_area(entry); }, painted_share, skip);
}

std::vector<Hit> rank_hits(const std::vector<MeshResult>& results, const std::function<double(int)>& total_area,
                           double painted_share, int skip) {
  std::vector<Hit> hits;
  const double share = std::max(painted_share, 1e-12);
  for (const auto& r : results) {
    if (r.entry == skip) continue;
    const double total = total_area(r.entry);
    for (std::size_t k = 0; k < r.regions.size(); ++k) {
      Hit h;
      h.entry = r.entry;
      h.region = static_cast<int>(k);
      h.area = r.regions[k].area;
      h.mean_q = r.regions[k].mean_q;
      h.share = h.area / std::max(total, 1e-300);
      hits.push_back(h);
    }
  }
  auto mismatch = [&](const Hit& h) { return std::abs(std::log(std::max(h.share, 1e-12) / share)); };
  // Shares within 10% of each other count as equal (sized answers all match the painted share
  // up to a vertex), so that depth decides among them.
  std::stable_sort(hits.begin(), hits.end(), [&](const Hit& a, const Hit& b) {
    const double ma = std::floor(mismatch(a) / 0.1), mb = std::floor(mismatch(b) / 0.1);
    if (ma != mb) return ma < mb;
    return a.mean_q < b.mean_q;
  });
  return hits;
}

std::vector<int> QueryIndex::query_entry(const Ellipsoid& e, int entry, const Painted& painted,
                                         const AnswerOptions& options) const {
  if (options.extent == Extent::Ellipsoid) return query_entry(e, entry);
  const int s = slot_of_entry_.at(entry);
  if (s < 0) return {};
  const MeshView& p = prepared_[s].view;
  view_scan::ScanTerms t = view_scan::scan_terms(p, e, absent_);
  if (t.dims.empty() || !view_scan::view_has_meaning(p, painted)) return {};
  view_scan::cap_scan_axes(t, options.axis_cap);
  view_scan::add_placement(p, t, painted, options);
  std::vector<int> out;
  for (auto& g : view_scan::view_sized(p, t, painted, options, options.prune))
    out.insert(out.end(), g.begin(), g.end());
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<int> QueryIndex::query_entry(const Ellipsoid& e, int entry) const {
  const int s = slot_of_entry_.at(entry);
  if (s < 0) return {};
  const MeshView& p = prepared_[s].view;
  const view_scan::ScanTerms t = view_scan::scan_terms(p, e, absent_);
  if (!view_scan::view_may_intersect(p, t)) return {};
  return view_scan::view_inside(p, t, true);
}

MeshResult QueryIndex::result_of(const Prepared& p, const Ellipsoid& e, const Painted& painted,
                                 const AnswerOptions& options, bool with_regions) const {
  return view_scan::view_result(p.view, e, painted, options, with_regions, absent_);
}

MeshResult QueryIndex::query_one(const Ellipsoid& e, int entry, const Painted& painted,
                                 const AnswerOptions& options) const {
  const int s = slot_of_entry_.at(entry);
  if (s < 0) throw InputError(db_.entries()[entry].path.string() + " has no labels, so nothing to query");
  if (e.dims() != dims()) {
    throw InputError("the ellipsoid has " + std::to_string(e.dims()) + " dimensions, the database " +
                     std::to_string(dims()));
  }
  return result_of(prepared_[s], e, painted, options, true);
}

std::vector<MeshResult> QueryIndex::query(const Ellipsoid& e, bool with_regions) const {
  return query(e, Painted{}, AnswerOptions{Extent::Ellipsoid}, with_regions);
}

std::vector<MeshResult> QueryIndex::query(const Ellipsoid& e, const Painted& painted, const AnswerOptions& options,
                                          bool with_regions) const {
  if (prepared_.empty()) throw InputError(db_.dir().string() + ": the database has no labeled mesh to query");
  if (e.dims() != dims()) {
    throw InputError("the ellipsoid has " + std::to_string(e.dims()) + " dimensions, the database " +
                     std::to_string(dims()));
  }
  std::vector<MeshResult> results(prepared_.size());
  tbb::parallel_for(std::size_t{0}, prepared_.size(),
                    [&](std::size_t k) { results[k] = result_of(prepared_[k], e, painted, options, with_regions); });
  return results;
}

std::vector<int> donor_region(const QueryIndex& index, int source, const std::vector<int>& selection, int goal,
                              const FitOptions& fit, double* fit_ms, double* query_ms) {
  const auto& entries = index.database().entries();
  const Mesh& mesh = *entries.at(source).mesh;
  const auto t0 = std::chrono::steady_clock::now();
  const Ellipsoid ellipsoid = fit_ellipsoid(mesh, index.descriptor(source), selection, fit);
  const auto t1 = std::chrono::steady_clock::now();
  const AnswerOptions options;
  const Painted painted = painted_region(mesh, index.descriptor(source), selection, options.placement_weight > 0.0);
  auto answer = index.query_one(ellipsoid, goal, painted, options);
  std::sort(answer.regions.begin(), answer.regions.end(),
            [](const auto& x, const auto& y) { return x.mean_q < y.mean_q; });
  std::vector<int> region;
  for (std::size_t k = 0; k < answer.regions.size() && k < static_cast<std::size_t>(painted.pieces); ++k) {
    region.insert(region.end(), answer.regions[k].vertices.begin(), answer.regions[k].vertices.end());
  }
  std::sort(region.begin(), region.end());
  const auto t2 = std::chrono::steady_clock::now();
  if (fit_ms) *fit_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
  if (query_ms) *query_ms = std::chrono::duration<double, std::milli>(t2 - t1).count();
  return region;
}

StoreIndex::StoreIndex(const semantic::Store& store, AbsentLabel absent) : absent_(absent) {
  for (const auto& e : store.entries()) meshes_.push_back(e.mesh);
  label_space_ = store.label_space();
  rebuild_views();
}

int StoreIndex::add(const Mesh& mesh, const semantic::Descriptor& descriptor) {
  const std::string bytes =
      semantic::encode_stored_mesh(mesh.origin, 0, 0, &mesh, &descriptor, semantic::StoredMesh::Labeled, "");
  added_.emplace_back((bytes.size() + 7) / 8, 0);
  std::memcpy(added_.back().data(), bytes.data(), bytes.size());
  auto m = std::make_unique<semantic::StoredMesh>();
  std::string why;
  if (!semantic::decode_stored_mesh(reinterpret_cast<const char*>(added_.back().data()), bytes.size(), *m, &why)) {
    throw InputError(mesh.origin + ": cannot lay out its descriptor (" + why + ")");
  }
  for (const auto& l : m->labels) label_space_.push_back(l);
  std::sort(label_space_.begin(), label_space_.end());
  label_space_.erase(std::unique(label_space_.begin(), label_space_.end()), label_space_.end());
  meshes_.push_back(m.get());
  added_meshes_.push_back(std::move(m));
  rebuild_views();
  return static_cast<int>(meshes_.size()) - 1;
}

void StoreIndex::rebuild_views() {
  views_.clear();
  frames_.clear();
  const std::size_t dims = label_space_.size();
  std::size_t labeled = 0;
  for (const semantic::StoredMesh* m : meshes_) labeled += m && m->labeled() ? 1 : 0;
  frames_.reserve(labeled);  // the views point into it
  for (std::size_t i = 0; i < meshes_.size(); ++i) {
    const semantic::StoredMesh* m = meshes_[i];
    if (!m || !m->labeled()) continue;
    MeshView v;
    v.entry = static_cast<int>(i);
    v.n = m->num_vertices;
    v.far = m->far;
    v.clusters = m->num_clusters;
    v.cluster_vertices = m->cluster_vertices;
    v.vertex_slot = m->vertex_slot;
    v.column.assign(dims, nullptr);
    v.cluster_lo.assign(dims, nullptr);
    v.cluster_hi.assign(dims, nullptr);
    v.present.assign(dims, 0);
    v.lo.assign(dims, static_cast<double>(m->far));
    v.hi.assign(dims, static_cast<double>(m->far));
    // The stored frame per label, into the label space (a column the mesh lacks: no area, no
    // parts, as placement_frame leaves it).
    PlacementFrame& frame = frames_.emplace_back();
    frame.label.assign(dims, PlacedPart{});
    frame.parts.assign(dims, {});
    const double* part = m->frame_part;
    for (std::size_t l = 0; l < m->labels.size(); ++l) {
      const auto it = std::lower_bound(label_space_.begin(), label_space_.end(), m->labels[l]);
      const std::size_t d = static_cast<std::size_t>(it - label_space_.begin());
      const double* whole = m->frame_label + 4 * l;
      frame.label[d] = PlacedPart{Eigen::Vector3d(whole[0], whole[1], whole[2]), whole[3]};
      for (std::uint32_t k = 0; k < m->frame_part_count[l]; ++k, part += 4)
        frame.parts[d].push_back(PlacedPart{Eigen::Vector3d(part[0], part[1], part[2]), part[3]});
      v.column[d] = m->values + l * static_cast<std::size_t>(m->num_vertices);
      v.cluster_lo[d] = m->cluster_lo + l * static_cast<std::size_t>(m->num_clusters);
      v.cluster_hi[d] = m->cluster_hi + l * static_cast<std::size_t>(m->num_clusters);
      v.present[d] = static_cast<char>(m->present[l]);
      v.lo[d] = m->lo[l];
      v.hi[d] = m->hi[l];
    }
    v.areas = m->areas;
    v.total_area = m->total_area;
    v.adjacency_offset = m->adjacency_offset;
    v.adjacency = m->adjacency;
    v.frame = &frame;
    for (std::size_t i = 0; i < 3; ++i) {
      v.position[i] = m->position + i * static_cast<std::size_t>(m->num_vertices);
      v.position_lo[i] = m->position_lo + i * static_cast<std::size_t>(m->num_clusters);
      v.position_hi[i] = m->position_hi + i * static_cast<std::size_t>(m->num_clusters);
    }
    views_.push_back(std::move(v));
  }
}

double StoreIndex::total_area(int entry) const {
  const semantic::StoredMesh* m = meshes_.at(static_cast<std::size_t>(entry));
  return m ? m->total_area : 0.0;
}

std::vector<MeshResult> StoreIndex::query(const Ellipsoid& e, const Painted& painted, const AnswerOptions& options,
                                          bool with_regions) const {
  if (views_.empty()) throw InputError("the database has no labeled mesh to query");
  if (e.dims() != dims()) {
    throw InputError("the ellipsoid has " + std::to_string(e.dims()) + " dimensions, the database " +
                     std::to_string(dims()));
  }
  std::vector<MeshResult> results(views_.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, views_.size()), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t k = r.begin(); k < r.end(); ++k) {
      // The next mesh's block bounds, which its answer reads first, fetched during this one's.
      if (k + 1 < r.end()) {
        const MeshView& next = views_[k + 1];
        for (std::size_t d = 0; d < next.cluster_lo.size(); ++d) {
          const float* lo = next.cluster_lo[d];
          const float* hi = next.cluster_hi[d];
          if (!lo) continue;
          for (long c = 0; c < next.clusters; c += 16) {
            __builtin_prefetch(lo + c);
            __builtin_prefetch(hi + c);
          }
        }
      }
      results[k] = view_scan::view_result(views_[k], e, painted, options, with_regions, absent_);
    }
  });
  return results;
}

}  // namespace graft::select
