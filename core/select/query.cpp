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
#include "core/select/landmarks.hpp"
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

Painted painted_region(const Mesh& mesh, const Eigen::MatrixXd& descriptor, const std::vector<int>& selection) {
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
    if (v < 0 || v >= mesh.num_vertices()) throw InputError("selected vertex " + std::to_string(v) + " is not on the mesh");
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
      for (int l = 0; l < descriptor.cols(); ++l) on[static_cast<std::size_t>(l)] += descriptor(v, l) <= 0.0 ? 1.0 : 0.0;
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
        if (part[static_cast<std::size_t>(u)] < 0 && own[static_cast<std::size_t>(u)] == own[static_cast<std::size_t>(s)]) {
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
      if (std::isfinite(x)) top(part[static_cast<std::size_t>(v)], l) = std::max(top(part[static_cast<std::size_t>(v)], l), x);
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
    if (extra == Extra::Tips) {
      const long labels = p.descriptor.cols();
      Eigen::MatrixXd tips = Eigen::MatrixXd::Constant(p.descriptor.rows(), labels, std::numeric_limits<double>::infinity());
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
    for (int i = 0; i < dims; ++i) {
      const float* col = view.column[static_cast<std::size_t>(i)];
      for (long k = 0; k < n; ++k) {
        const std::size_t c = static_cast<std::size_t>(i * view.clusters + k / kBlock);
        const float x = col[p.cluster_vertices[static_cast<std::size_t>(k)]];
        p.cluster_lo[c] = std::min(p.cluster_lo[c], x);
        p.cluster_hi[c] = std::max(p.cluster_hi[c], x);
      }
      view.cluster_lo.push_back(p.cluster_lo.data() + i * view.clusters);
      view.cluster_hi.push_back(p.cluster_hi.data() + i * view.clusters);
    }
    p.areas = graft::vertex_areas(*e.mesh);
    for (double a : p.areas) view.total_area += a;
    view.areas = p.areas.data();
    const TriMesh& tri = e.mesh->tri();
    p.adjacency_offset.assign(static_cast<std::size_t>(n) + 1, 0);
    for (auto vh : tri.vertices()) {
      int k = 0;
      for (auto w : tri.vv_range(vh)) {
        (void)w;
        ++k;
      }
      p.adjacency_offset[static_cast<std::size_t>(vh.idx()) + 1] = k;
    }
    for (long v = 0; v < n; ++v) p.adjacency_offset[v + 1] += p.adjacency_offset[v];
    p.adjacency.resize(static_cast<std::size_t>(p.adjacency_offset.back()));
    for (auto vh : tri.vertices()) {
      int at = p.adjacency_offset[static_cast<std::size_t>(vh.idx())];
      for (auto w : tri.vv_range(vh)) p.adjacency[static_cast<std::size_t>(at++)] = w.idx();
    }
    view.adjacency_offset = p.adjacency_offset.data();
    view.adjacency = p.adjacency.data();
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

double QueryIndex::total_area(int entry) const {
  const int s = slot_of_entry_.at(entry);
  if (s < 0) throw InputError(db_.entries()[entry].path.string() + " has no labels");
  return prepared_[s].view.total_area;
}

std::vector<Hit> rank_hits(const std::vector<MeshResult>& results, const QueryIndex& index, double painted_share,
                           int skip) {
  return rank_hits(results, [&](int entry) { return index.total_area(entry); }, painted_share, skip);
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

namespace {

// The dimensions a query on one mesh scans, with their centers and 1/a^2, as floats.
struct ScanTerms {
  std::vector<int> dims;
  std::vector<float> center, inv2;
};

ScanTerms scan_terms(const MeshView& p, const Ellipsoid& e, AbsentLabel absent) {
  ScanTerms t;
  for (int i = 0; i < e.dims(); ++i) {
    if (!std::isfinite(e.axes[i])) continue;
    if (!p.present[i] && absent == AbsentLabel::Skip) continue;
    t.dims.push_back(i);
    t.center.push_back(static_cast<float>(e.center[i]));
    t.inv2.push_back(static_cast<float>(1.0 / (e.axes[i] * e.axes[i])));
  }
  return t;
}

void cap_scan_axes(ScanTerms& t, double cap) {
  if (cap <= 0.0) return;
  for (float& w : t.inv2) w = std::max(w, static_cast<float>(1.0 / (cap * cap)));
}

// The box of a mesh's descriptors misses the ellipsoid if even its closest point to the center
// has q >= 1: nothing inside, skip the mesh.
bool view_may_intersect(const MeshView& p, const ScanTerms& t) {
  if (t.dims.empty()) return false;  // no constrained label on this mesh: no evidence, nothing retrieved
  double q = 0.0;
  for (std::size_t k = 0; k < t.dims.size(); ++k) {
    const int i = t.dims[k];
    const double c = std::clamp(static_cast<double>(t.center[k]), p.lo[i], p.hi[i]);
    const double d = c - t.center[k];
    q += d * d * t.inv2[k];
  }
  return q < 1.0;
}

double view_q(const MeshView& p, const ScanTerms& t, int v) {
  double q = 0.0;
  for (std::size_t k = 0; k < t.dims.size(); ++k) {
    const float* col = p.column[static_cast<std::size_t>(t.dims[k])];
    const double d = static_cast<double>(col ? col[v] : p.far) - t.center[k];
    q += d * d * t.inv2[k];
  }
  return q;
}

// No vertex of block `c` has a float q below this. The bound is the box's in double, lowered by
// far more than the float sum's rounding (a relative 2^-24 per term), so pruning never drops a
// vertex the full scan keeps.
double cluster_floor(const MeshView& p, const ScanTerms& t, long c) {
  double q = 0.0;
  for (std::size_t k = 0; k < t.dims.size(); ++k) {
    const std::size_t i = static_cast<std::size_t>(t.dims[k]);
    const double lo = p.cluster_lo[i] ? p.cluster_lo[i][c] : p.far;
    const double hi = p.cluster_hi[i] ? p.cluster_hi[i][c] : p.far;
    const double d = std::clamp(static_cast<double>(t.center[k]), lo, hi) - t.center[k];
    q += d * d * t.inv2[k];
  }
  return q * (1.0 - 1e-4) - 1e-30;
}

// Every q of vertices [b, b + len) into q[0..len), in float, one column at a time (vectorized).
void block_q(const MeshView& p, const ScanTerms& t, long b, long len, float* q) {
  for (long j = 0; j < len; ++j) q[j] = 0.0f;
  for (std::size_t k = 0; k < t.dims.size(); ++k) {
    const float* col = p.column[static_cast<std::size_t>(t.dims[k])];
    const float c = t.center[k], w = t.inv2[k];
    if (col) {
      col += b;
      for (long j = 0; j < len; ++j) {
        const float d = col[j] - c;
        q[j] += d * d * w;
      }
    } else {
      const float d = p.far - c;
      for (long j = 0; j < len; ++j) q[j] += d * d * w;
    }
  }
}

// The same for the vertices `members[0..len)` (a cluster), into q[0..len): the same float
// operations per vertex, so the same q.
void gathered_q(const MeshView& p, const ScanTerms& t, const int* members, long len, float* q) {
  for (long j = 0; j < len; ++j) q[j] = 0.0f;
  for (std::size_t k = 0; k < t.dims.size(); ++k) {
    const float* col = p.column[static_cast<std::size_t>(t.dims[k])];
    const float c = t.center[k], w = t.inv2[k];
    if (col) {
      for (long j = 0; j < len; ++j) {
        const float d = col[members[j]] - c;
        q[j] += d * d * w;
      }
    } else {
      const float d = p.far - c;
      for (long j = 0; j < len; ++j) q[j] += d * d * w;
    }
  }
}

float single_q(const MeshView& p, const ScanTerms& t, int v) {
  float q = 0.0f;
  for (std::size_t k = 0; k < t.dims.size(); ++k) {
    const float* col = p.column[static_cast<std::size_t>(t.dims[k])];
    const float d = (col ? col[v] : p.far) - t.center[k];
    q += d * d * t.inv2[k];
  }
  return q;
}

// Blocks of rows (one block per cluster): each block's q lives in L1 while the scanned columns
// stream through it once; blocks whose bounds keep them outside are not read (with `prune`);
// large meshes split their blocks over the threads.
std::vector<int> view_inside(const MeshView& p, const ScanTerms& t, bool prune) {
  constexpr long kBlock = semantic::kStoreClusterSize;
  constexpr long kChunk = 32 * kBlock;  // rows per parallel task
  const long n = p.n;
  const long chunks = (n + kChunk - 1) / kChunk;
  std::vector<std::vector<int>> found(static_cast<std::size_t>(chunks));
  auto scan = [&](long chunk) {
    std::vector<int>& out = found[static_cast<std::size_t>(chunk)];
    alignas(64) float q[kBlock];
    const long end = std::min(n, (chunk + 1) * kChunk);
    for (long b = chunk * kChunk; b < end; b += kBlock) {
      const long len = std::min(kBlock, end - b);
      if (prune) {
        // Cluster by cluster, each in its vertices' own order.
        if (cluster_floor(p, t, b / kBlock) >= 1.0) continue;
        const int* members = p.cluster_vertices + b;
        gathered_q(p, t, members, len, q);
        for (long j = 0; j < len; ++j) {
          if (q[j] < 1.0f) out.push_back(members[j]);
        }
      } else {
        block_q(p, t, b, len, q);
        for (long j = 0; j < len; ++j) {
          if (q[j] < 1.0f) out.push_back(static_cast<int>(b + j));
        }
      }
    }
  };
  if (chunks <= 1) {
    if (chunks == 1) scan(0);
  } else {
    tbb::parallel_for(long{0}, chunks, scan);
  }
  std::vector<int> out;
  if (chunks == 1) {
    out = std::move(found[0]);
  } else {
    for (auto& f : found) out.insert(out.end(), f.begin(), f.end());
  }
  if (prune) std::sort(out.begin(), out.end());
  return out;
}

bool view_has_meaning(const MeshView& p, const Painted& painted) {
  if (painted.labels.empty()) return true;  // painted off every label: nothing to require
  for (int l : painted.labels) {
    if (l >= 0 && l < static_cast<int>(p.present.size()) && p.present[static_cast<std::size_t>(l)]) return true;
  }
  return false;
}

// connected_regions over the view's adjacency (the mesh's vv order, so the same regions in the
// same order).
std::vector<std::vector<int>> view_regions(const MeshView& p, const std::vector<int>& vertices) {
  std::vector<int> region(static_cast<std::size_t>(p.n), -2);  // -2: not in the set
  for (int v : vertices) region[static_cast<std::size_t>(v)] = -1;
  std::vector<std::vector<int>> out;
  std::vector<int> stack;
  for (int start : vertices) {
    if (region[static_cast<std::size_t>(start)] != -1) continue;
    const int id = static_cast<int>(out.size());
    out.emplace_back();
    region[static_cast<std::size_t>(start)] = id;
    stack.push_back(start);
    while (!stack.empty()) {
      const int v = stack.back();
      stack.pop_back();
      out[static_cast<std::size_t>(id)].push_back(v);
      for (int k = p.adjacency_offset[v]; k < p.adjacency_offset[v + 1]; ++k) {
        const int w = p.adjacency[k];
        if (region[static_cast<std::size_t>(w)] == -1) {
          region[static_cast<std::size_t>(w)] = id;
          stack.push_back(w);
        }
      }
    }
    std::sort(out[static_cast<std::size_t>(id)].begin(), out[static_cast<std::size_t>(id)].end());
  }
  return out;
}

// Per-thread arrays of the sweep, kept between meshes at their defaults (parent -1, area 0, no
// group, no block computed) and reset only where a sweep touched them, so that a mesh costs what
// its answer touches, not its size.
struct SweepScratch {
  std::vector<int> parent, group_of;
  std::vector<double> area;
  std::vector<float> q;
  std::vector<char> known;  // q[v] computed
  std::vector<char> block_done;
  void reserve(long n, long blocks) {
    if (static_cast<long>(parent.size()) < n) {
      parent.resize(static_cast<std::size_t>(n), -1);
      group_of.resize(static_cast<std::size_t>(n), -1);
      area.resize(static_cast<std::size_t>(n), 0.0);
      q.resize(static_cast<std::size_t>(n), 0.0f);
      known.resize(static_cast<std::size_t>(n), 0);
    }
    if (static_cast<long>(block_done.size()) < blocks) block_done.resize(static_cast<std::size_t>(blocks), 0);
  }
};

SweepScratch& sweep_scratch() {
  thread_local SweepScratch s;
  return s;
}

// The sub-level sets of q, swept upwards with a union-find over the mesh's edges (a watershed):
// the first connected region to cover the needed area is the answer's core, and any other
// region that is already comparably large at that level is a further occurrence of the meaning
// (the descriptor cannot tell left from right, so both hands come up together). Each further
// occurrence then grows to the same size, lowest q first, so that all of them have the painted
// share of the mesh. Written here because no packaged library sweeps a vertex function's
// sub-level sets on a mesh graph (Boost's incremental components lack the area bookkeeping
// and the early stop).
//
// With `prune`, q is computed block by block in the order of the blocks' lower bounds, only until
// the vertices the sweep takes are known to be the lowest (the next block's bound lies above
// them), and for the neighbours the growth reaches. The vertices taken, their order (q, then
// index) and so the regions are those of the full scan.
std::vector<std::vector<int>> view_sized(const MeshView& p, const ScanTerms& t, const Painted& painted,
                                         const AnswerOptions& o, bool prune) {
  const long n = p.n;
  if (n == 0) return {};
  constexpr long kBlock = semantic::kStoreClusterSize;
  const double need = std::clamp(painted.share * o.scale / std::max(painted.pieces, 1), 0.0, 1.0) * p.total_area;
  SweepScratch& s = sweep_scratch();
  const long blocks = (n + kBlock - 1) / kBlock;
  s.reserve(n, blocks);
  float* q = s.q.data();
  std::vector<long> computed;
  std::vector<int> singles;  // vertices computed one by one (neighbours the growth reaches)
  alignas(64) float block[kBlock];
  // Block c: with pruning a cluster (its vertices scattered), else consecutive vertices.
  auto members_of = [&](long c, long j) { return prune ? p.cluster_vertices[c * kBlock + j] : static_cast<int>(c * kBlock + j); };
  // keep_to_labels: a vertex off every painted label is taken last.
  const bool keep = o.keep_to_labels && !painted.labels.empty();
  auto off_labels = [&](int v) {
    for (int l : painted.labels) {
      const float* col = l < static_cast<int>(p.column.size()) ? p.column[static_cast<std::size_t>(l)] : nullptr;
      if (col && col[v] <= 0.0f) return false;
    }
    return true;
  };
  auto compute = [&](long c) {
    if (s.block_done[static_cast<std::size_t>(c)]) return false;
    s.block_done[static_cast<std::size_t>(c)] = 1;
    computed.push_back(c);
    const long len = std::min(kBlock, n - c * kBlock);
    if (prune) {
      gathered_q(p, t, p.cluster_vertices + c * kBlock, len, block);
      for (long j = 0; j < len; ++j) q[p.cluster_vertices[c * kBlock + j]] = block[j];
    } else {
      block_q(p, t, c * kBlock, len, q + c * kBlock);
    }
    for (long j = 0; j < len; ++j) s.known[static_cast<std::size_t>(members_of(c, j))] = 1;
    if (keep) {
      for (long j = 0; j < len; ++j) {
        const int v = members_of(c, j);
        if (off_labels(v)) q[v] = std::numeric_limits<float>::infinity();
      }
    }
    return true;
  };
  auto ensure_q = [&](int v) {
    if (s.known[static_cast<std::size_t>(v)]) return;
    s.known[static_cast<std::size_t>(v)] = 1;
    singles.push_back(v);
    q[v] = keep && off_labels(v) ? std::numeric_limits<float>::infinity() : single_q(p, t, v);
  };
  auto by_q = [&](int a, int b) { return q[a] < q[b] || (q[a] == q[b] && a < b); };
  // Blocks by their lower bound; without pruning every block is computed at once.
  std::vector<std::pair<double, long>> floors;
  std::vector<int> pool;  // computed vertices not yet taken
  if (prune) {
    floors.reserve(static_cast<std::size_t>(blocks));
    for (long c = 0; c < blocks; ++c) floors.emplace_back(cluster_floor(p, t, c), c);
    std::sort(floors.begin(), floors.end());
  } else {
    for (long c = 0; c < blocks; ++c) compute(c);
    pool.resize(static_cast<std::size_t>(n));
    for (long v = 0; v < n; ++v) pool[static_cast<std::size_t>(v)] = static_cast<int>(v);
  }
  std::size_t next = 0;  // next block of `floors`
  auto add_block = [&](long c) {
    if (!compute(c)) return;
    for (long j = 0; j < std::min(kBlock, n - c * kBlock); ++j) pool.push_back(members_of(c, j));
  };
  std::vector<int> order;  // the vertices taken, lowest q first
  auto find = [&](int v) {
    while (s.parent[v] != v) {
      s.parent[v] = s.parent[s.parent[v]];
      v = s.parent[v];
    }
    return v;
  };
  // Only the lowest-q vertices take part: a count for about one and a half times the needed area,
  // doubled until the sweep completes. The vertices are taken in the same order whatever the
  // batches, so the count changes the cost only: a compact core completes within the first batch,
  // and every vertex counted beyond it is computed, selected and sorted for nothing.
  long m = std::min<long>(n, static_cast<long>(1.5 * n * need / std::max(p.total_area, 1e-300)) + 64);
  int core = -1;
  long added = 0;
  while (core < 0) {
    const std::size_t want = static_cast<std::size_t>(m) - order.size();
    if (prune) {
      // Blocks join until the `want`-th lowest of the pool is below every block left.
      // (The `want`-th lowest is below a bound iff `want` of the pool are: a count, cheaper than
      // a selection after every block.)
      while (next < floors.size()) {
        if (pool.size() >= want) {
          const double bound = floors[next].first;
          std::size_t below = 0;
          for (int v : pool) below += q[v] < bound ? 1 : 0;
          if (below >= want) break;
        }
        add_block(floors[next++].second);
      }
    }
    std::nth_element(pool.begin(), pool.begin() + static_cast<long>(want - 1), pool.end(), by_q);
    std::sort(pool.begin(), pool.begin() + static_cast<long>(want), by_q);
    order.insert(order.end(), pool.begin(), pool.begin() + static_cast<long>(want));
    pool.erase(pool.begin(), pool.begin() + static_cast<long>(want));
    for (; added < m && core < 0; ++added) {
      // The vertices come in order of q, scattered over the mesh's arrays, and the sweep waited
      // on memory for each one's area and neighbours (perf: most of its time on the query
      // benchmark). Fetch them a few vertices ahead: the same work, overlapped.
      constexpr long kAhead = 16;
      if (added + kAhead < static_cast<long>(order.size())) {
        const int u = order[static_cast<std::size_t>(added + kAhead)];
        __builtin_prefetch(p.areas + u);
        __builtin_prefetch(p.adjacency_offset + u);
        __builtin_prefetch(&s.parent[static_cast<std::size_t>(u)]);
        __builtin_prefetch(&s.area[static_cast<std::size_t>(u)]);
      }
      if (added + kAhead / 2 < static_cast<long>(order.size())) {
        const int u = order[static_cast<std::size_t>(added + kAhead / 2)];
        __builtin_prefetch(p.adjacency + p.adjacency_offset[u]);
      }
      if (added + kAhead / 4 < static_cast<long>(order.size())) {
        const int u = order[static_cast<std::size_t>(added + kAhead / 4)];
        for (int k = p.adjacency_offset[u]; k < p.adjacency_offset[u + 1]; ++k) {
          __builtin_prefetch(&s.parent[static_cast<std::size_t>(p.adjacency[k])]);
        }
      }
      const int v = order[static_cast<std::size_t>(added)];
      s.parent[v] = v;
      s.area[v] = p.areas[v];
      for (int k = p.adjacency_offset[v]; k < p.adjacency_offset[v + 1]; ++k) {
        const int w = p.adjacency[k];
        if (s.parent[w] < 0) continue;
        const int a = find(v), b = find(w);
        if (a == b) continue;
        s.parent[a] = b;
        s.area[b] += s.area[a];
      }
      if (s.area[find(v)] >= need) core = find(v);
    }
    if (core >= 0 || m == n) break;
    m = std::min<long>(n, 2 * m);
  }
  if (core < 0) {  // the whole mesh is too small a component for the share: take its largest part
    for (long i = 0; i < added; ++i) {
      const int r = find(order[static_cast<std::size_t>(i)]);
      if (core < 0 || s.area[r] > s.area[core]) core = r;
    }
  }
  // The occurrences: the core, then every comparably large region at the core's level.
  std::vector<int> roots{core};
  for (long i = 0; i < added; ++i) {
    const int v = order[static_cast<std::size_t>(i)];
    if (s.parent[v] == v && v != core && s.area[v] >= o.instance_fraction * need) roots.push_back(v);
  }
  std::vector<std::vector<int>> groups(roots.size());
  std::vector<double> group_area(roots.size(), 0.0);
  for (long i = 0; i < added; ++i) {
    const int v = order[static_cast<std::size_t>(i)];
    const int r = find(v);
    const auto it = std::find(roots.begin(), roots.end(), r);
    if (it == roots.end()) continue;
    const std::size_t g = static_cast<std::size_t>(it - roots.begin());
    groups[g].push_back(v);
    group_area[g] += p.areas[v];
  }
  for (std::size_t g = 0; g < groups.size(); ++g) {
    for (int v : groups[g]) s.group_of[v] = static_cast<int>(g);
  }
  // Grow each further occurrence to the needed area through its lowest-q neighbours.
  for (std::size_t g = 1; g < groups.size(); ++g) {
    using Item = std::pair<float, int>;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> frontier;
    auto push_neighbours = [&](int v) {
      for (int k = p.adjacency_offset[v]; k < p.adjacency_offset[v + 1]; ++k) {
        const int w = p.adjacency[k];
        if (s.group_of[w] >= 0) continue;
        ensure_q(w);
        frontier.emplace(q[w], w);
      }
    };
    for (int v : groups[g]) push_neighbours(v);
    while (group_area[g] < need && !frontier.empty()) {
      const int v = frontier.top().second;
      frontier.pop();
      if (s.group_of[v] >= 0) continue;
      s.group_of[v] = static_cast<int>(g);
      groups[g].push_back(v);
      group_area[g] += p.areas[v];
      push_neighbours(v);
    }
  }
  // Back to the defaults where this sweep wrote.
  for (const int v : order) {
    s.parent[v] = -1;
    s.area[v] = 0.0;
  }
  for (const auto& g : groups) {
    for (int v : g) s.group_of[v] = -1;
  }
  for (long c : computed) {
    s.block_done[static_cast<std::size_t>(c)] = 0;
    for (long j = 0; j < std::min(kBlock, n - c * kBlock); ++j) s.known[static_cast<std::size_t>(members_of(c, j))] = 0;
  }
  for (int v : singles) s.known[static_cast<std::size_t>(v)] = 0;
  for (auto& g : groups) std::sort(g.begin(), g.end());
  return groups;
}

// One mesh's answer. `on_label(v, l)`: vertex v lies on label l (d_l = 0).
MeshResult view_result(const MeshView& p, const Ellipsoid& e, const Painted& painted, const AnswerOptions& options,
                       bool with_regions, AbsentLabel absent) {
  MeshResult r;
  r.entry = p.entry;
  r.vertex_count = static_cast<int>(p.n);
  ScanTerms t = scan_terms(p, e, absent);
  std::vector<std::vector<int>> groups;
  if (options.extent == Extent::Share) {
    if (t.dims.empty() || !view_has_meaning(p, painted)) {
      r.rejected = true;
      return r;
    }
    cap_scan_axes(t, options.axis_cap);
    if (painted.whole_labels) {
      // Whole parts painted ask for those parts: each mesh answers with its own vertices of the
      // same labels (d_l = 0), whatever their share of it (a pig's legs are shorter than a cow's).
      std::vector<int> own;
      for (int v = 0; v < static_cast<int>(p.n); ++v) {
        for (int l : painted.whole) {
          const float* col = l < static_cast<int>(p.column.size()) ? p.column[static_cast<std::size_t>(l)] : nullptr;
          if (col && col[v] <= 0.0f) {
            own.push_back(v);
            break;
          }
        }
      }
      groups = view_regions(p, own);
    } else {
      groups = view_sized(p, t, painted, options, options.prune);
    }
    for (const auto& g : groups) r.selected.insert(r.selected.end(), g.begin(), g.end());
    std::sort(r.selected.begin(), r.selected.end());
  } else {
    if (!view_may_intersect(p, t)) {
      r.rejected = true;
      return r;
    }
    r.selected = view_inside(p, t, options.prune);
    if (!with_regions) return r;
    groups = view_regions(p, r.selected);
  }
  if (!with_regions) return r;
  for (auto& verts : groups) {
    Region region;
    for (int v : verts) {
      region.area += p.areas[v];
      region.mean_q += view_q(p, t, v);
    }
    region.mean_q /= static_cast<double>(verts.size());
    region.vertices = std::move(verts);
    r.regions.push_back(std::move(region));
  }
  std::sort(r.regions.begin(), r.regions.end(), [](const Region& a, const Region& b) { return a.area > b.area; });
  return r;
}

}  // namespace

std::vector<int> QueryIndex::query_entry(const Ellipsoid& e, int entry, const Painted& painted,
                                         const AnswerOptions& options) const {
  if (options.extent == Extent::Ellipsoid) return query_entry(e, entry);
  const int s = slot_of_entry_.at(entry);
  if (s < 0) return {};
  const MeshView& p = prepared_[s].view;
  ScanTerms t = scan_terms(p, e, absent_);
  if (t.dims.empty() || !view_has_meaning(p, painted)) return {};
  cap_scan_axes(t, options.axis_cap);
  std::vector<int> out;
  for (auto& g : view_sized(p, t, painted, options, options.prune)) out.insert(out.end(), g.begin(), g.end());
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<int> QueryIndex::query_entry(const Ellipsoid& e, int entry) const {
  const int s = slot_of_entry_.at(entry);
  if (s < 0) return {};
  const MeshView& p = prepared_[s].view;
  const ScanTerms t = scan_terms(p, e, absent_);
  if (!view_may_intersect(p, t)) return {};
  return view_inside(p, t, true);
}

MeshResult QueryIndex::result_of(const Prepared& p, const Ellipsoid& e, const Painted& painted,
                                 const AnswerOptions& options, bool with_regions) const {
  return view_result(p.view, e, painted, options, with_regions, absent_);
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
  const Painted painted = painted_region(mesh, index.descriptor(source), selection);
  auto answer = index.query_one(ellipsoid, goal, painted, AnswerOptions{});
  std::sort(answer.regions.begin(), answer.regions.end(), [](const auto& x, const auto& y) { return x.mean_q < y.mean_q; });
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
  const std::string bytes = semantic::encode_stored_mesh(mesh.origin, 0, 0, &mesh, &descriptor,
                                                         semantic::StoredMesh::Labeled, "");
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
  const std::size_t dims = label_space_.size();
  for (std::size_t i = 0; i < meshes_.size(); ++i) {
    const semantic::StoredMesh* m = meshes_[i];
    if (!m || !m->labeled()) continue;
    MeshView v;
    v.entry = static_cast<int>(i);
    v.n = m->num_vertices;
    v.far = m->far;
    v.clusters = m->num_clusters;
    v.cluster_vertices = m->cluster_vertices;
    v.column.assign(dims, nullptr);
    v.cluster_lo.assign(dims, nullptr);
    v.cluster_hi.assign(dims, nullptr);
    v.present.assign(dims, 0);
    v.lo.assign(dims, static_cast<double>(m->far));
    v.hi.assign(dims, static_cast<double>(m->far));
    for (std::size_t l = 0; l < m->labels.size(); ++l) {
      const auto it = std::lower_bound(label_space_.begin(), label_space_.end(), m->labels[l]);
      const std::size_t d = static_cast<std::size_t>(it - label_space_.begin());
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
  tbb::parallel_for(std::size_t{0}, views_.size(),
                    [&](std::size_t k) { results[k] = view_result(views_[k], e, painted, options, with_regions, absent_); });
  return results;
}

}  // namespace graft::select
