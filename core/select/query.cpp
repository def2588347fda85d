#include "core/select/query.hpp"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/mesh/topology.hpp"
#include "core/util/error.hpp"

namespace graft::select {

QueryIndex::QueryIndex(const semantic::Database& db, semantic::Normalization normalization)
    : db_(db), normalization_(normalization) {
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
    p.lo = Eigen::VectorXd::Constant(dims, std::numeric_limits<double>::infinity());
    p.hi = Eigen::VectorXd::Constant(dims, -std::numeric_limits<double>::infinity());
    for (int i = 0; i < dims; ++i) {
      for (int v = 0; v < p.descriptor.rows(); ++v) {
        const double x = p.descriptor(v, i);
        if (!std::isfinite(x)) continue;
        p.lo[i] = std::min(p.lo[i], x);
        p.hi[i] = std::max(p.hi[i], x);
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

// The box of a mesh's descriptors misses the ellipsoid if even its closest point to the center
// has q >= 1: nothing inside, skip the mesh. Dimensions where the whole mesh is infinite (a
// missing label) are ignored like in q().
bool QueryIndex::may_intersect(const Prepared& p, const Ellipsoid& e) const {
  double q = 0.0;
  for (int i = 0; i < e.dims(); ++i) {
    if (!std::isfinite(e.axes[i]) || !(p.lo[i] <= p.hi[i])) continue;
    const double c = std::clamp(e.center[i], p.lo[i], p.hi[i]);
    const double t = (c - e.center[i]) / e.axes[i];
    q += t * t;
  }
  return q < 1.0;
}

std::vector<int> QueryIndex::inside(const Prepared& p, const Ellipsoid& e) const {
  const long n = p.descriptor.rows();
  // Column by column: each pass is one contiguous, vectorizable sweep over the vertices.
  Eigen::ArrayXd q = Eigen::ArrayXd::Zero(n);
  for (int i = 0; i < e.dims(); ++i) {
    if (!std::isfinite(e.axes[i])) continue;
    const auto col = p.descriptor.col(i).array();
    const double inv = 1.0 / e.axes[i];
    // An infinite value (label absent or unreachable) contributes nothing, as in Ellipsoid::q.
    q += col.isFinite().select(((col - e.center[i]) * inv).square(), 0.0);
  }
  std::vector<int> out;
  for (long v = 0; v < n; ++v) {
    if (q[v] < 1.0) out.push_back(static_cast<int>(v));
  }
  return out;
}

std::vector<int> QueryIndex::query_entry(const Ellipsoid& e, int entry) const {
  const int s = slot_of_entry_.at(entry);
  if (s < 0) return {};
  const Prepared& p = prepared_[s];
  if (!may_intersect(p, e)) return {};
  return inside(p, e);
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
    if (!may_intersect(p, e)) {
      r.rejected = true;
      return;
    }
    r.selected = inside(p, e);
    if (!with_regions) return;
    const Mesh& mesh = *db_.entries()[p.entry].mesh;
    for (auto& verts : connected_regions(mesh, r.selected)) {
      Region region;
      for (int v : verts) {
        region.area += p.areas[v];
        region.mean_q += e.q(p.descriptor.data() + v, p.descriptor.rows());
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
