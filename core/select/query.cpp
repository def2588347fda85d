#include "core/select/query.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/mesh/topology.hpp"
#include "core/util/error.hpp"

namespace graft::select {

const char* to_string(AbsentLabel a) { return a == AbsentLabel::Skip ? "skip" : "far"; }

AbsentLabel parse_absent(const std::string& name) {
  if (name == "skip") return AbsentLabel::Skip;
  if (name == "far") return AbsentLabel::Far;
  throw InputError("unknown absent-label policy '" + name + "' (use far or skip)");
}

QueryIndex::QueryIndex(const semantic::Database& db, semantic::Normalization normalization, AbsentLabel absent)
    : db_(db), normalization_(normalization), absent_(absent) {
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
    const int dims = static_cast<int>(p.descriptor.cols());
    const long n = p.descriptor.rows();
    double far = 0.0;
    p.present.assign(dims, 0);
    for (int i = 0; i < dims; ++i) {
      for (long v = 0; v < n; ++v) {
        const double x = p.descriptor(v, i);
        if (!std::isfinite(x)) continue;
        p.present[i] = 1;
        far = std::max(far, x);
      }
    }
    if (far <= 0.0) far = 1.0;
    p.values = p.descriptor.cast<float>();
    p.lo = Eigen::VectorXd::Constant(dims, std::numeric_limits<double>::infinity());
    p.hi = Eigen::VectorXd::Constant(dims, -std::numeric_limits<double>::infinity());
    for (int i = 0; i < dims; ++i) {
      float* col = p.values.col(i).data();
      for (long v = 0; v < n; ++v) {
        if (!std::isfinite(col[v])) col[v] = static_cast<float>(far);
        p.lo[i] = std::min(p.lo[i], static_cast<double>(col[v]));
        p.hi[i] = std::max(p.hi[i], static_cast<double>(col[v]));
      }
    }
    p.areas = graft::vertex_areas(*e.mesh);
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

QueryIndex::Terms QueryIndex::terms(const Prepared& p, const Ellipsoid& e) const {
  Terms t;
  for (int i = 0; i < e.dims(); ++i) {
    if (!std::isfinite(e.axes[i])) continue;
    if (!p.present[i] && absent_ == AbsentLabel::Skip) continue;
    t.dims.push_back(i);
    t.center.push_back(static_cast<float>(e.center[i]));
    t.inv2.push_back(static_cast<float>(1.0 / (e.axes[i] * e.axes[i])));
  }
  return t;
}

// The box of a mesh's descriptors misses the ellipsoid if even its closest point to the center
// has q >= 1: nothing inside, skip the mesh.
bool QueryIndex::may_intersect(const Prepared& p, const Terms& t) const {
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

double QueryIndex::q_of(const Prepared& p, const Terms& t, int v) const {
  double q = 0.0;
  for (std::size_t k = 0; k < t.dims.size(); ++k) {
    const double d = static_cast<double>(p.values(v, t.dims[k])) - t.center[k];
    q += d * d * t.inv2[k];
  }
  return q;
}

// Blocks of rows: each block's q lives in L1 while the scanned columns stream through it once,
// in float, vectorized; large meshes split their blocks over the threads.
std::vector<int> QueryIndex::inside(const Prepared& p, const Terms& t) const {
  constexpr long kBlock = 512;
  constexpr long kChunk = 32 * kBlock;  // rows per parallel task
  const long n = p.values.rows();
  const long chunks = (n + kChunk - 1) / kChunk;
  std::vector<std::vector<int>> found(static_cast<std::size_t>(chunks));
  const std::size_t nt = t.dims.size();
  auto scan = [&](long chunk) {
    std::vector<int>& out = found[static_cast<std::size_t>(chunk)];
    alignas(64) float q[kBlock];
    const long end = std::min(n, (chunk + 1) * kChunk);
    for (long b = chunk * kChunk; b < end; b += kBlock) {
      const long len = std::min(kBlock, end - b);
      for (long j = 0; j < len; ++j) q[j] = 0.0f;
      for (std::size_t k = 0; k < nt; ++k) {
        const float* col = p.values.col(t.dims[k]).data() + b;
        const float c = t.center[k], w = t.inv2[k];
        for (long j = 0; j < len; ++j) {
          const float d = col[j] - c;
          q[j] += d * d * w;
        }
      }
      for (long j = 0; j < len; ++j) {
        if (q[j] < 1.0f) out.push_back(static_cast<int>(b + j));
      }
    }
  };
  if (chunks <= 1) {
    if (chunks == 1) scan(0);
  } else {
    tbb::parallel_for(long{0}, chunks, scan);
  }
  if (chunks == 1) return std::move(found[0]);
  std::vector<int> out;
  for (auto& f : found) out.insert(out.end(), f.begin(), f.end());
  return out;
}

std::vector<int> QueryIndex::query_entry(const Ellipsoid& e, int entry) const {
  const int s = slot_of_entry_.at(entry);
  if (s < 0) return {};
  const Prepared& p = prepared_[s];
  const Terms t = terms(p, e);
  if (!may_intersect(p, t)) return {};
  return inside(p, t);
}

std::vector<MeshResult> QueryIndex::query(const Ellipsoid& e, bool with_regions) const {
  if (prepared_.empty()) throw InputError(db_.dir().string() + ": the database has no labeled mesh to query");
  if (e.dims() != dims()) {
    throw InputError("the ellipsoid has " + std::to_string(e.dims()) + " dimensions, the database " +
                     std::to_string(dims()));
  }
  std::vector<MeshResult> results(prepared_.size());
  tbb::parallel_for(std::size_t{0}, prepared_.size(), [&](std::size_t k) {
    const Prepared& p = prepared_[k];
    MeshResult& r = results[k];
    r.entry = p.entry;
    r.vertex_count = static_cast<int>(p.descriptor.rows());
    const Terms t = terms(p, e);
    if (!may_intersect(p, t)) {
      r.rejected = true;
      return;
    }
    r.selected = inside(p, t);
    if (!with_regions) return;
    const Mesh& mesh = *db_.entries()[p.entry].mesh;
    for (auto& verts : connected_regions(mesh, r.selected)) {
      Region region;
      for (int v : verts) {
        region.area += p.areas[v];
        region.mean_q += q_of(p, t, v);
      }
      region.mean_q /= static_cast<double>(verts.size());
      region.vertices = std::move(verts);
      r.regions.push_back(std::move(region));
    }
    std::sort(r.regions.begin(), r.regions.end(), [](const Region& a, const Region& b) { return a.area > b.area; });
  });
  return results;
}

}  // namespace graft::select
